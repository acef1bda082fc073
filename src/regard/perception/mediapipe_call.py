"""One MediaPipe solution call without the wrapper's per-call class.

``SolutionBase.process`` of ``mediapipe==0.10.21`` (the legacy ``solutions`` API) feeds the
image to the graph, waits for it, then builds a brand-new ``collections.namedtuple`` *class*
for the outputs, on every call. Defining that class (``namedtuple`` compiles its source with
``eval``) costs 0.3-0.6 ms on a laptop CPU: a tenth of a face-mesh run, paid again for each
pose call. :func:`run_solution` does what ``process`` does for a single-image graph (same
stream, same simulated 30 fps timestamps, same output conversion) and returns the outputs as a
:class:`types.SimpleNamespace` with the same field names. It reads the solution's own
attributes; if they are not there (another MediaPipe version), it calls ``process``.

MediaPipe itself is not imported here: the functions take a solution object built by the
adapters (:mod:`regard.perception.faces`, :mod:`regard.perception.bodies`).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["run_solution"]

_FRAME_US = 33333
"""The timestamp step ``SolutionBase.process`` uses (a simulated 30 fps video), microseconds."""


def run_solution(solution: Any, image_rgb: npt.NDArray[np.uint8]) -> Any:
    """``solution.process(image_rgb)``, without building a namedtuple class per call.

    Parameters
    ----------
    solution
        A MediaPipe ``SolutionBase`` (``FaceMesh``, ``FaceDetection``, ``Pose``...).
    image_rgb
        ``(H, W, 3)`` uint8 RGB image.

    Returns
    -------
    An object with one attribute per output stream, as ``process`` gives (None where the graph
    gave nothing).
    """
    graph = getattr(solution, "_graph", None)
    inputs = getattr(solution, "_input_stream_type_info", None)
    outputs = getattr(solution, "_output_stream_type_info", None)
    got = getattr(solution, "_graph_outputs", None)
    if graph is None or not inputs or outputs is None or got is None or len(inputs) != 1:
        return solution.process(image_rgb)
    if image_rgb.ndim != 3 or image_rgb.shape[2] != 3:
        raise ValueError("Input image must contain three channel rgb data.")
    got.clear()
    stream, kind = next(iter(inputs.items()))
    solution._simulated_timestamp += _FRAME_US
    packet = solution._make_packet(kind, image_rgb).at(solution._simulated_timestamp)
    graph.add_packet_to_input_stream(stream=stream, packet=packet)
    graph.wait_until_idle()
    content = solution._get_packet_content
    return SimpleNamespace(
        **{name: content(t, got[name]) if name in got else None for name, t in outputs.items()}
    )
