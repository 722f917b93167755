"""``.npy`` arrays over a pipe, shared by the closed loop (sinrl's environment) and its Lava
bridge (Lava's): imports nothing but numpy."""

import numpy as np


class Pipe:
    """A pipe's ``read`` / ``write`` alone: numpy then streams ``.npy`` arrays through it (a
    real file object it would ask for its position, which a pipe does not have)."""

    def __init__(self, stream) -> None:
        self.stream = stream

    def read(self, size: int = -1) -> bytes:
        return self.stream.read(size)

    def write(self, data) -> int:
        return self.stream.write(data)


def send(stream, array: np.ndarray) -> None:
    """Write ``array`` to ``stream`` as one ``.npy`` record and flush."""
    np.lib.format.write_array(Pipe(stream), np.ascontiguousarray(array))
    stream.flush()


def receive(stream) -> np.ndarray:
    """The next ``.npy`` record of ``stream`` (``ValueError`` once it has closed)."""
    return np.lib.format.read_array(Pipe(stream))
