"""Facial expression over the seven FER-2013 classes, for 002's intention model (002 §3.2.1).

Two estimators share the :class:`EmotionEstimator` protocol (``estimate(face, image_bgr) ->
EmotionEstimate``):

:class:`GeometricEmotion` (the default, no download)
    Reads the face mesh's geometry. The 3-D landmarks are put in a face-aligned frame (origin
    between the outer eye corners, x along them, y from chin to forehead, units of the outer
    eye-corner span), which removes head rotation, distance and image scale. Eight ratios
    follow the Facial Action Coding System's action units, each compared with its value on
    MediaPipe's canonical (neutral) face and divided by the change of a full expression:

    ========================  =======================================  ==================
    ratio                     landmarks                                 action units
    ========================  =======================================  ==================
    mouth-corner lift         corners 61/291 vs. lip centre 13/14       AU12 (up), AU15
    mouth width               61 to 291                                 AU12, AU20
    mouth opening             13 to 14                                  AU25-27
    brow raise                brows 105/334 over upper lids 159/386     AU1+2 (up), AU4
    brow gap                  inner brows 55 to 285                     AU4 (together)
    eye opening               lids 159-145, 386-374                     AU5 (wide), AU7
    upper-lip raise           subnasale 2 to upper lip 0                AU9/10 (shorter)
    inner-brow lift           inner 107/336 over outer 70/300 brows     AU1 (sadness)
    ========================  =======================================  ==================

    Each class's score is a weighted sum of the rectified deviations that define it in FACS
    (happiness AU6+12, sadness AU1+4+15, surprise AU1+2+5+26, fear AU1+2+4+5+20+26, anger
    AU4+5+7+23, disgust AU9+15+16; Ekman & Friesen's EMFACS), neutral a constant; a softmax
    turns scores into probabilities.

    **Limits.** Geometry alone misses what texture shows (wrinkles of AU6 and AU9, the
    nasolabial furrow), so disgust and anger are the weakest classes and a posed "Duchenne"
    smile is not told from a polite one. Everyone's neutral face differs from the canonical
    one (a downturned mouth reads as a little sad): :meth:`GeometricEmotion.calibrated` takes a
    person's own neutral face as the reference. Head turns beyond about 45 degrees, where
    the mesh's depth is guessed, and faces under about 60 px between the eye corners, where
    lips and lids span a few pixels, make the ratios noisy. It is a cue for an intention
    model, not a validated classifier.

:class:`FerModelEmotion` (optional)
    Runs a FER-2013 classifier the user supplies: an ONNX file through OpenCV's ``cv2.dnn``
    or a TorchScript file through torch, on the 48 x 48 grayscale face crop that FER-2013 was
    made of. Nothing is downloaded; without the file a clear error names where to put it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from regard.errors import ConfigError, DependencyNotInstalled
from regard.types import Emotion

__all__ = [
    "FER_CLASSES",
    "EmotionEstimate",
    "EmotionEstimator",
    "FaceGeometry",
    "FerModelConfig",
    "FerModelEmotion",
    "GeometricEmotion",
    "GeometricEmotionConfig",
    "default_fer_model_path",
    "face_features",
]

FloatArray = npt.NDArray[np.float64]

FER_CLASSES: tuple[Emotion, ...] = (
    Emotion.ANGRY,
    Emotion.DISGUST,
    Emotion.FEAR,
    Emotion.HAPPY,
    Emotion.SAD,
    Emotion.SURPRISE,
    Emotion.NEUTRAL,
)
"""FER-2013's label order (0 = angry ... 6 = neutral), the order of model outputs."""


class FaceGeometry(Protocol):
    """What the estimators read of a face (:class:`regard.perception.faces.FaceDetection`)."""

    @property
    def bbox_px(self) -> tuple[float, float, float, float]: ...

    @property
    def landmarks_px(self) -> FloatArray: ...


@dataclass(frozen=True, slots=True)
class EmotionEstimate:
    """Probabilities over the seven FER classes (they sum to 1)."""

    probabilities: Mapping[Emotion, float]

    @property
    def top(self) -> Emotion:
        """The most probable class."""
        return max(FER_CLASSES, key=lambda e: self.probabilities.get(e, 0.0))

    @property
    def confidence(self) -> float:
        """The top class's probability."""
        return float(self.probabilities.get(self.top, 0.0))


@runtime_checkable
class EmotionEstimator(Protocol):
    """Facial expression of one face in one frame."""

    def estimate(self, face: FaceGeometry, image_bgr: npt.NDArray[np.uint8]) -> EmotionEstimate:
        """Class probabilities for ``face`` (full-image landmarks) in ``image_bgr``."""
        ...


def _softmax(scores: FloatArray) -> FloatArray:
    z = scores - scores.max()
    e = np.exp(z)
    return np.asarray(e / e.sum())


def _estimate(values: FloatArray) -> EmotionEstimate:
    return EmotionEstimate({e: float(p) for e, p in zip(FER_CLASSES, values, strict=True)})


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------

_FEATURES = (
    "mouth_corner_lift", "mouth_width", "mouth_open", "brow_raise", "brow_gap", "eye_open",
    "upper_lip", "inner_brow_lift",
)  # fmt: skip

_USED = (0, 2, 10, 13, 14, 33, 55, 61, 70, 105, 107, 145, 152, 159, 263, 285, 291, 300, 334,
         336, 374, 386)  # fmt: skip
"""The face-mesh landmarks the geometric estimator reads."""

_AT = {k: i for i, k in enumerate(_USED)}
_USED_INDEX = np.array(_USED, dtype=np.intp)
_TO_MODEL_AXES = np.array([1.0, -1.0, -1.0])


def _linear(terms: tuple[tuple[tuple[float, int], ...], ...]) -> FloatArray:
    """The (8, 22) matrix of the features' coefficients on the used landmarks' coordinates."""
    out = np.zeros((len(terms), len(_USED)))
    for row, pairs in enumerate(terms):
        for coefficient, landmark in pairs:
            out[row, _AT[landmark]] += coefficient
    out.setflags(write=False)
    return out


# Each feature is linear in the face-frame coordinates (module docstring order): the y terms
# and the x terms of the ratios that face_features returns.
_ON_Y = _linear((
    ((0.5, 61), (0.5, 291), (-0.5, 13), (-0.5, 14)),  # mouth-corner lift over the lip centre
    (),  # mouth width (x)
    ((1.0, 13), (-1.0, 14)),  # mouth opening
    ((0.5, 105), (-0.5, 159), (0.5, 334), (-0.5, 386)),  # brow raise over the upper lids
    (),  # brow gap (x)
    ((0.5, 159), (-0.5, 145), (0.5, 386), (-0.5, 374)),  # eye opening
    ((1.0, 2), (-1.0, 0)),  # upper-lip height
    ((0.5, 107), (-0.5, 70), (0.5, 336), (-0.5, 300)),  # inner-brow lift
))  # fmt: skip
_ON_X = _linear((
    (), ((1.0, 291), (-1.0, 61)), (), (), ((1.0, 285), (-1.0, 55)), (), (), (),
))  # fmt: skip


def face_features(landmarks: FloatArray, *, image_axes: bool = True) -> FloatArray:
    """The eight expression ratios of a face (see the module docstring), shape (8,).

    Parameters
    ----------
    landmarks
        Face-mesh landmarks, (468 or 478, 3). With ``image_axes`` (the default) they are image
        coordinates (x right, y down px, z MediaPipe's depth, smaller = closer, scaled like
        x); otherwise model coordinates (x subject's left, y up, z out of the face), e.g.
        :func:`regard.perception.face_model.canonical_face_model`.

    Returns
    -------
    numpy.ndarray
        In the order mouth-corner lift, mouth width, mouth opening, brow raise, brow gap, eye
        opening, upper-lip height, inner-brow lift, in units of the outer eye-corner span; NaN
        where the face frame is degenerate.
    """
    p = np.asarray(landmarks, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] < 468 or p.shape[1] != 3:
        raise ConfigError(f"face landmarks must have shape (468 or 478, 3), got {p.shape}")
    p = p[_USED_INDEX]
    if image_axes:
        p = p * _TO_MODEL_AXES  # to x left-of-subject, y up, z out of the face
    right, left = p[_AT[33]], p[_AT[263]]
    span_vec = left - right
    span = math.sqrt(float(span_vec @ span_vec))
    if not span > 1e-9 or not np.isfinite(p).all():
        return np.full(len(_FEATURES), np.nan)
    ex = span_vec / span
    up = p[_AT[10]] - p[_AT[152]]
    up = up - float(up @ ex) * ex
    norm = math.sqrt(float(up @ up))
    if not norm > 1e-9:
        return np.full(len(_FEATURES), np.nan)
    ey = up / norm
    # the face frame's x (along the eye corners) and y (up) of each landmark, in spans
    centred = p - 0.5 * (right + left)
    x = centred @ (ex / span)
    y = centred @ (ey / span)
    return np.asarray(_ON_X @ x + _ON_Y @ y)


def _canonical_features() -> FloatArray:
    from regard.perception.face_model import canonical_face_model

    return face_features(canonical_face_model(), image_axes=False)


_WEIGHTS: Mapping[Emotion, tuple[tuple[str, float, int], ...]] = {
    # (feature, weight, sign of the deviation that counts: +1 increase, -1 decrease)
    Emotion.HAPPY: (("mouth_corner_lift", 2.0, 1), ("mouth_width", 1.0, 1)),
    Emotion.SAD: (("mouth_corner_lift", 2.0, -1), ("inner_brow_lift", 1.0, 1),
                  ("mouth_open", -0.5, 1)),
    Emotion.SURPRISE: (("brow_raise", 1.5, 1), ("mouth_open", 1.5, 1), ("eye_open", 1.0, 1)),
    Emotion.FEAR: (("brow_raise", 1.0, 1), ("eye_open", 1.0, 1), ("mouth_width", 1.0, 1),
                   ("mouth_open", 0.5, 1), ("mouth_corner_lift", -1.0, 1),
                   ("brow_gap", 0.5, -1)),
    Emotion.ANGRY: (("brow_raise", 1.5, -1), ("brow_gap", 1.5, -1), ("eye_open", 0.5, -1),
                    ("mouth_width", 0.5, -1)),
    Emotion.DISGUST: (("upper_lip", 2.0, -1), ("mouth_corner_lift", 0.5, -1),
                      ("eye_open", 0.5, -1)),
}  # fmt: skip
"""Which rectified deviations make each class's score (FACS prototypes, see the docstring)."""


@dataclass(frozen=True, slots=True)
class GeometricEmotionConfig:
    """Settings of :class:`GeometricEmotion`."""

    full_change: tuple[float, ...] = (0.08, 0.10, 0.25, 0.08, 0.05, 0.03, 0.04, 0.04)
    """The change of each ratio (module docstring order) in a full expression, in eye-corner
    spans: a deviation this large counts 1. Regard's choice, from the ranges a face mesh
    shows between neutral and posed expressions."""
    neutral_score: float = 1.0
    """The neutral class's constant score: deviations must add up to more to beat it."""
    sharpness: float = 2.0
    """Scores are multiplied by this before the softmax (higher = more decided)."""
    reference: tuple[float, ...] | None = None
    """The ratios of the neutral face; None uses MediaPipe's canonical face."""

    def __post_init__(self) -> None:
        if len(self.full_change) != len(_FEATURES) or not all(
            0.0 < v < math.inf for v in self.full_change
        ):
            raise ConfigError(
                f"GeometricEmotionConfig.full_change must be {len(_FEATURES)} values > 0, got "
                f"{self.full_change!r}"
            )
        if not math.isfinite(self.neutral_score):
            raise ConfigError("GeometricEmotionConfig.neutral_score must be finite")
        if not 0.0 < self.sharpness < math.inf:
            raise ConfigError(
                f"GeometricEmotionConfig.sharpness={self.sharpness!r} must be finite and > 0"
            )
        if self.reference is not None and (
            len(self.reference) != len(_FEATURES)
            or not all(math.isfinite(v) for v in self.reference)
        ):
            raise ConfigError(
                f"GeometricEmotionConfig.reference must be {len(_FEATURES)} finite values"
            )


class GeometricEmotion:
    """The download-free default: expression from face-mesh geometry (module docstring)."""

    def __init__(self, config: GeometricEmotionConfig | None = None) -> None:
        self.config = config if config is not None else GeometricEmotionConfig()
        reference = self.config.reference
        self._reference = (
            np.asarray(reference, dtype=np.float64) if reference is not None
            else _canonical_features()
        )  # fmt: skip
        self._scale = np.asarray(self.config.full_change, dtype=np.float64)
        terms = [
            (FER_CLASSES.index(emotion), _FEATURES.index(name), weight, sign)
            for emotion, entries in _WEIGHTS.items()
            for name, weight, sign in entries
        ]
        self._class, self._feature, self._weight, self._sign = (
            np.array([t[i] for t in terms]) for i in range(4)
        )
        self._neutral = FER_CLASSES.index(Emotion.NEUTRAL)

    def calibrated(self, neutral_landmarks_px: FloatArray) -> GeometricEmotion:
        """A copy whose neutral reference is this person's own neutral face (image landmarks)."""
        features = face_features(neutral_landmarks_px)
        if not np.all(np.isfinite(features)):
            raise ConfigError("the neutral face's landmarks give no usable face frame")
        c = self.config
        return GeometricEmotion(
            GeometricEmotionConfig(c.full_change, c.neutral_score, c.sharpness,
                                   tuple(float(v) for v in features))
        )  # fmt: skip

    def scores(self, landmarks_px: FloatArray) -> FloatArray:
        """Each FER class's score (before the softmax), in :data:`FER_CLASSES` order."""
        deviation = (face_features(landmarks_px) - self._reference) / self._scale
        out: FloatArray = np.zeros(len(FER_CLASSES))
        if np.isfinite(deviation).all():
            # each class: the sum of weight * max(0, sign * deviation) over its features
            terms = self._weight * np.maximum(0.0, self._sign * deviation[self._feature])
            out = np.bincount(self._class, weights=terms, minlength=len(FER_CLASSES)).astype(
                np.float64
            )
        out[self._neutral] = self.config.neutral_score
        return np.asarray(out, dtype=np.float64)

    def estimate(
        self, face: FaceGeometry, image_bgr: npt.NDArray[np.uint8] | None = None
    ) -> EmotionEstimate:
        """Probabilities from the face's landmarks (the image is not used)."""
        return _estimate(_softmax(self.config.sharpness * self.scores(face.landmarks_px)))


# --------------------------------------------------------------------------------------------
# A FER-2013 model file
# --------------------------------------------------------------------------------------------

FER_MODEL_ENV = "REGARD_FER_MODEL"
"""Environment variable that names the FER-2013 model file."""


def default_fer_model_path() -> Path:
    """Where :class:`FerModelEmotion` looks without a path: ``$REGARD_FER_MODEL``, else
    ``~/.cache/regard/models/fer2013.onnx``."""
    named = os.environ.get(FER_MODEL_ENV)
    if named:
        return Path(named).expanduser()
    return Path.home() / ".cache" / "regard" / "models" / "fer2013.onnx"


@dataclass(frozen=True, slots=True)
class FerModelConfig:
    """How a FER-2013 model wants its input and gives its output."""

    input_size: int = 48
    """Side of the square grayscale input, px (FER-2013's images are 48 x 48)."""
    mean: float = 0.0
    """Subtracted from the [0, 1] pixel values."""
    std: float = 1.0
    """Then divided by this."""
    crop_scale: float = 1.2
    """The square crop's side over the face box's larger side (FER-2013 crops show the whole
    face with a little margin)."""
    output: Literal["logits", "probabilities"] = "logits"
    """What the model returns: a softmax is applied to logits."""
    classes: tuple[Emotion, ...] = field(default=FER_CLASSES)
    """The class of each output, in order (FER-2013's by default)."""

    def __post_init__(self) -> None:
        if self.input_size < 8:
            raise ConfigError(f"FerModelConfig.input_size={self.input_size!r} must be >= 8")
        if not 0.0 < self.std < math.inf or not math.isfinite(self.mean):
            raise ConfigError(
                f"FerModelConfig mean={self.mean!r}, std={self.std!r}: std must be > 0"
            )
        if not 0.5 <= self.crop_scale <= 4.0:
            raise ConfigError(f"FerModelConfig.crop_scale={self.crop_scale!r} is outside 0.5..4")
        if self.output not in ("logits", "probabilities"):
            raise ConfigError(
                f"FerModelConfig.output={self.output!r} is not 'logits' or 'probabilities'"
            )
        if sorted(e.value for e in self.classes) != sorted(e.value for e in FER_CLASSES):
            raise ConfigError("FerModelConfig.classes must name each of the 7 FER classes once")


def face_crop_gray(
    image_bgr: npt.NDArray[np.uint8],
    bbox_px: tuple[float, float, float, float],
    size: int,
    crop_scale: float,
) -> npt.NDArray[np.float32] | None:
    """The face as a ``size`` x ``size`` grayscale crop in [0, 1] (None when off the image).

    The square around the box's centre, ``crop_scale`` times its larger side, is cut out; parts
    outside the image are filled with the edge pixels.
    """
    import cv2

    x0, y0, x1, y1 = (float(v) for v in bbox_px)
    side = crop_scale * max(x1 - x0, y1 - y0)
    if not side >= 2.0:
        return None
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    h, w = image_bgr.shape[:2]
    a0, b0 = round(cx - side / 2), round(cy - side / 2)
    a1, b1 = round(cx + side / 2), round(cy + side / 2)
    if a1 <= 0 or b1 <= 0 or a0 >= w or b0 >= h:
        return None
    gray = cv2.cvtColor(image_bgr[max(b0, 0):min(b1, h), max(a0, 0):min(a1, w)],
                        cv2.COLOR_BGR2GRAY)  # fmt: skip
    gray = cv2.copyMakeBorder(gray, max(-b0, 0), max(b1 - h, 0), max(-a0, 0), max(a1 - w, 0),
                              cv2.BORDER_REPLICATE)  # fmt: skip
    resized = cv2.resize(gray, (size, size), interpolation=cv2.INTER_AREA)
    return np.asarray(resized, dtype=np.float32) / np.float32(255.0)


class FerModelEmotion:
    """A FER-2013 classifier from a file: ONNX (OpenCV ``cv2.dnn``) or TorchScript (torch).

    The model takes a ``(1, 1, S, S)`` float32 tensor (S = :attr:`FerModelConfig.input_size`,
    grayscale in [0, 1], then ``(x - mean) / std``) and returns 7 scores in
    :attr:`FerModelConfig.classes` order.

    Use :meth:`from_file`; the constructor takes an already loaded callable.
    """

    def __init__(self, run: Any, config: FerModelConfig | None = None, source: str = "") -> None:
        self._run = run
        self.config = config if config is not None else FerModelConfig()
        self.source = source
        self.failed = 0
        """Faces that gave no crop (off the image) and were reported neutral."""

    @classmethod
    def from_file(
        cls, path: str | Path | None = None, config: FerModelConfig | None = None
    ) -> FerModelEmotion:
        """Load ``path`` (``.onnx``, or ``.pt``/``.pth``/``.ts`` TorchScript); the default path
        is :func:`default_fer_model_path`.

        Raises
        ------
        ConfigError
            When the file is missing (the message says where to put one) or cannot be loaded.
        DependencyNotInstalled
            When OpenCV (ONNX) or torch (TorchScript) is not installed.
        """
        file = Path(path).expanduser() if path is not None else default_fer_model_path()
        if not file.is_file():
            raise ConfigError(
                f"no FER-2013 model file at {file}: put a FER-2013 expression classifier there "
                f"(ONNX, or TorchScript .pt), or name it with ${FER_MODEL_ENV} or a path; it "
                "takes a 1x1x48x48 grayscale face in [0, 1] and returns 7 scores in FER order "
                "(angry, disgust, fear, happy, sad, surprise, neutral). regard downloads none; "
                "without one the geometric estimator is used"
            )
        suffix = file.suffix.lower()
        if suffix == ".onnx":
            try:
                import cv2
            except ImportError as exc:  # pragma: no cover - depends on the installation
                raise DependencyNotInstalled("opencv", "camera", "an ONNX FER model") from exc
            try:
                net = cv2.dnn.readNetFromONNX(str(file))
            except cv2.error as exc:
                raise ConfigError(f"{file}: OpenCV cannot read this ONNX model: {exc}") from exc

            def run_onnx(batch: npt.NDArray[np.float32]) -> FloatArray:
                net.setInput(batch)
                return np.asarray(net.forward(), dtype=np.float64)

            return cls(run_onnx, config, str(file))
        if suffix in (".pt", ".pth", ".ts", ".torchscript"):
            try:
                import torch
            except ImportError as exc:  # pragma: no cover - depends on the installation
                raise DependencyNotInstalled("torch", "rl", "a TorchScript FER model") from exc
            try:
                module = torch.jit.load(str(file), map_location="cpu")  # type: ignore[no-untyped-call]
            except (RuntimeError, ValueError) as exc:
                raise ConfigError(
                    f"{file}: not a TorchScript model (save one with torch.jit.save; a bare "
                    f"state dict has no architecture): {exc}"
                ) from exc
            module.eval()

            def run_torch(batch: npt.NDArray[np.float32]) -> FloatArray:
                with torch.no_grad():
                    out = module(torch.from_numpy(batch))
                return np.asarray(out.detach().cpu().numpy(), dtype=np.float64)

            return cls(run_torch, config, str(file))
        raise ConfigError(
            f"{file}: unknown model format {suffix!r}; use .onnx or a TorchScript .pt/.ts file"
        )

    def estimate(self, face: FaceGeometry, image_bgr: npt.NDArray[np.uint8]) -> EmotionEstimate:
        """Probabilities for the face's crop of ``image_bgr``."""
        c = self.config
        crop = face_crop_gray(image_bgr, face.bbox_px, c.input_size, c.crop_scale)
        if crop is None:
            self.failed += 1
            return _estimate(np.eye(len(FER_CLASSES))[FER_CLASSES.index(Emotion.NEUTRAL)])
        batch = ((crop - np.float32(c.mean)) / np.float32(c.std))[None, None].astype(np.float32)
        scores = np.asarray(self._run(batch), dtype=np.float64).reshape(-1)
        if scores.shape != (len(FER_CLASSES),):
            raise ConfigError(
                f"{self.source or 'the FER model'} returned {scores.size} scores; a FER-2013 "
                f"model returns {len(FER_CLASSES)}"
            )
        probabilities = _softmax(scores) if c.output == "logits" else scores / scores.sum()
        by_class = dict(zip(c.classes, probabilities, strict=True))
        return _estimate(np.array([by_class[e] for e in FER_CLASSES]))
