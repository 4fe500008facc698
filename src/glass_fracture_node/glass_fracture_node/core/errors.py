"""The one error type the core raises for bad input."""


class FractureError(ValueError):
    """A contact, pane, material or parameter the core cannot fracture.

    The message names the field, its value and what is accepted; the node
    sends it on the wire as ``ShardArray.reason``.
    """
