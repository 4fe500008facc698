"""`make demo`: start the fracture node as its own process, send it the default contact over DDS,
receive the shards, print the derived parameters and write a pattern preview (SVG + PNG)."""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import time

import numpy as np
import rclpy
from glass_fracture_msgs_py.msg import ContactEvent, ShardArray

from glass_fracture_node.contacts import contact_msg
from glass_fracture_node.convert import pattern_from_msg, shards_from_msg, unpacked
from glass_fracture_node.core.parameters import ORIGIN_NAMES, PARAMETERS
from glass_fracture_node.launching import ros2_run, stop
from glass_fracture_node.node import SHARDS_QOS
from glass_fracture_node.preview import render_png, render_svg


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out", help="output folder")
    parser.add_argument("--speed", type=float, default=10.0, help="impact speed, m/s")
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    domain = int(os.environ.get("ROS_DOMAIN_ID", "57"))
    print(f"[demo] starting fracture_node (ros2 run glass_fracture_node fracture_node), DDS domain {domain}, loopback")
    process = ros2_run("glass_fracture_node", "fracture_node", domain_id=domain, log_path=out / "fracture_node.log")
    try:
        rclpy.init(domain_id=domain)
        node = rclpy.create_node("demo")
        received: list[ShardArray] = []
        node.create_subscription(ShardArray, "shards", lambda m: received.append(m), SHARDS_QOS)
        pub = node.create_publisher(ContactEvent, "contacts", 10)
        deadline = time.monotonic() + 60
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            if process.poll() is not None:
                print(f"[demo] fracture_node exited with {process.returncode}; see {out / 'fracture_node.log'}")
                return 1
            rclpy.spin_once(node, timeout_sec=0.1)
        contact = contact_msg(speed=args.speed)
        print("[demo] contact: baseball 0.145 kg at %.1f m/s on a 1 m x 1 m x 6 mm framed annealed pane, "
              "point (%.2f, %.2f) m" % (args.speed, contact.point_pane.x, contact.point_pane.y))
        sent = time.perf_counter()
        pub.publish(contact)
        while not received and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        if not received:
            print("[demo] no shards arrived within 60 s")
            return 1
        latency = time.perf_counter() - sent
        msg = received[0]
        if not msg.success:
            print(f"[demo] fracture failed: {msg.reason}")
            return 1
        p = msg.parameters
        print(f"[demo] shards received over DDS after {1000 * latency:.0f} ms")
        print("[demo] derived parameters:")
        print(f"    plate modulus E' = {p.plate_modulus:.4g} Pa, wave speed c = {p.wave_speed:.5g} m/s")
        print(f"    impact speed V = {p.impact_speed:.4g} m/s, V-hat = {p.speed_hat:.4g}, "
              f"kinetic energy = {p.kinetic_energy:.4g} J, branch radius = {p.branch_radius:.3g} m")
        for name, spec in PARAMETERS.items():
            value = getattr(p, name)
            shown = f"{int(value.value)}" if spec.integer else f"{value.value:.5g}"
            print(f"    {name:22s} = {shown:>10s} {spec.unit:6s} ({ORIGIN_NAMES[value.origin]})")
        data = shards_from_msg(msg)
        cracks = pattern_from_msg(msg.pattern)
        counts = {f: sum(1 for g, _ in cracks if g == f) for f in (0, 1, 2)}
        print(f"[demo] {len(data['meshes'])} shards; cracks: {counts[0]} radial, {counts[1]} branch, "
              f"{counts[2]} concentric; total area {data['area'].sum():.9f} m^2, mass {data['mass'].sum():.4f} kg")
        outline = unpacked(contact.pane.outline_xy, np.float64).reshape(-1, 2)
        bounds = (*outline.min(axis=0), *outline.max(axis=0))
        title = (f"{len(data['meshes'])} shards - {counts[0]} radials, {counts[1]} branches, {counts[2]} concentric - "
                 f"V = {p.impact_speed:.1f} m/s, V-hat = {p.speed_hat:.0f}")
        render_svg(out / "demo_pattern.svg", data["meshes"], cracks, bounds, title)
        render_png(out / "demo_pattern.png", data["meshes"], cracks, bounds, title)
        print(f"[demo] wrote {out / 'demo_pattern.svg'} and {out / 'demo_pattern.png'}")
        node.destroy_node()
        return 0
    finally:
        rclpy.try_shutdown()
        stop(process)


if __name__ == "__main__":
    sys.exit(main())
