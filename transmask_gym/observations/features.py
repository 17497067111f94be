"""Image features: a torchvision ResNet-18 trunk and a fixed, seeded projection per camera.

- :class:`ImageEncoder`: ``(B, H, W, 3)`` uint8 images -> ``(B, dim)`` float32 features.
- :func:`resolve_weights`: what a ``weights`` option means here and now (no network, ever).
- :func:`pin_weights`: the ``weights`` option that gives the weights a policy was trained with.
- :func:`imagenet_weights_file`: where torchvision's own cache keeps the ImageNet weights.
- :func:`get_encoder`: one shared encoder per (weights, dim, seed) in a process.
- :func:`build_trunk`, :func:`projection_matrix`, :func:`image_normalizer`: the pieces, shared
  with the trainable encoder (:mod:`transmask_gym.masking.pixels`).
- :data:`DEFAULT_IMAGE_DIM`, :data:`RESNET_DIM`.

Weights (``weights=``):

- ``"auto"`` (default): ImageNet weights if torchvision's cache already holds them (see
  :func:`imagenet_weights_file`), else a seeded random initialisation, with one warning per
  process that says how to get the ImageNet weights.
- ``"imagenet"``: the cached ImageNet weights, or an error naming the file to put there.
- ``"random"``: the seeded random initialisation, without a warning.
- a path: a ``state_dict`` file of a torchvision ResNet-18 (its ``fc`` keys are ignored).

Nothing here downloads: torchvision's download is never called. The resolved choice is
:attr:`ImageEncoder.weights_used` (``"imagenet"``, ``"random"`` or ``"file:<path>"``), which the
scene records in its layout's manifest entries and the demonstration cache key.

The trunk is torchvision's ``resnet18`` with ``fc`` removed (512 numbers after global average
pooling), in eval mode, fed ImageNet-normalised images at their own size, in ``channels_last``
memory format (the same numbers to float rounding; about 25 % faster on this CPU, see
``benchmarks/visual_overhead.py``). Unless ``dim == 512``,
the 512 numbers are multiplied by a fixed Gaussian matrix (seeded, scaled by ``1/sqrt(dim)``).

Threads: with ``threads=k`` on CPU the forward pass runs in one worker thread of this module
whose own torch thread count is ``k`` (OpenMP keeps that count per thread), so the caller's and
every other thread's torch setting is never touched, not even for the length of a call.
"""

from __future__ import annotations

import functools
import os
import threading
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import torch

from transmask_gym._optional import import_optional

__all__ = [
    "DEFAULT_IMAGE_DIM",
    "RESNET_DIM",
    "ImageEncoder",
    "build_trunk",
    "get_encoder",
    "image_normalizer",
    "imagenet_weights_file",
    "pin_weights",
    "projection_matrix",
    "resolve_weights",
]

RESNET_DIM = 512
DEFAULT_IMAGE_DIM = 64
_MEAN = np.array([0.485, 0.456, 0.406], dtype=np.float32)
_STD = np.array([0.229, 0.224, 0.225], dtype=np.float32)
_WARNED_RANDOM = False


def imagenet_weights_file() -> Path:
    """Where torchvision's loader caches ResNet-18's ImageNet weights (``$TORCH_HOME``)."""
    weights = import_optional("torchvision.models", extra="visual").ResNet18_Weights
    name = os.path.basename(weights.IMAGENET1K_V1.url)
    return Path(torch.hub.get_dir()) / "checkpoints" / name


def resolve_weights(weights: str) -> str:
    """The weights an encoder made with ``weights`` uses: ``imagenet``, ``random`` or ``file:…``.

    Raises:
        ValueError: For ``"imagenet"`` when the weights are not cached, or for a path that is
            not a file.

    >>> resolve_weights("random")
    'random'
    """
    if weights == "random":
        return "random"
    if weights in ("auto", "imagenet"):
        cached = imagenet_weights_file()
        if cached.is_file():
            return "imagenet"
        if weights == "imagenet":
            raise ValueError(
                f"ImageNet weights for ResNet-18 are not in torchvision's cache ({cached}) and "
                "are never downloaded here: copy the file there, pass image_weights=<path to a "
                "state_dict>, or use image_weights='random'."
            )
        return "random"
    path = Path(weights).expanduser()
    if not path.is_file():
        raise ValueError(
            f"image_weights={weights!r} is neither 'auto', 'imagenet', 'random' nor an existing "
            "file: pass the path of a ResNet-18 state_dict (torch.save(model.state_dict(), p))."
        )
    return f"file:{path.resolve()}"


def pin_weights(used: str) -> str:
    """The ``weights`` option that loads ``used`` (a :func:`resolve_weights` result) now.

    Evaluating a policy must feed it the features it was trained on: ``"auto"`` would follow
    whatever torchvision's cache holds at evaluation time.

    Raises:
        ValueError: When those weights cannot be had here (ImageNet not cached, file gone).

    >>> pin_weights("random")
    'random'
    """
    option = used.removeprefix("file:")
    try:
        now = resolve_weights(option)
    except ValueError as error:
        raise ValueError(
            f"The policy was trained on image features of {used!r} weights, which cannot be "
            f"loaded here ({error}) Evaluate where they are, or train again with these weights."
        ) from error
    if now != used:
        raise ValueError(
            f"The policy was trained on image features of {used!r} weights, but "
            f"image_weights={option!r} now resolves to {now!r}."
        )
    return option


class ImageEncoder:
    """ResNet-18 features of images, reduced to ``dim`` numbers by a fixed projection.

    Args:
        weights: ``"auto"``, ``"imagenet"``, ``"random"`` or a file path (module docstring).
        dim: Features per image (``512``: no projection).
        seed: Seed of the random initialisation and of the projection.
        device: Torch device (``"cpu"``, or ``"cuda"`` where there is one).
        threads: Torch CPU threads of the forward pass, run in a worker thread of its own (the
            caller's torch setting is never changed); 0 keeps the caller's. The default, 1, is
            the fast choice on a loaded CPU: on this 2-core machine shared with other jobs, a
            batch of two 84x84 images took 1.7 s with two threads (OpenMP workers waiting on
            each other) and 70 ms with one.

    Raises:
        ValueError: For bad weights (see :func:`resolve_weights`), a file that does not load as
            a ResNet-18 state dict, or ``dim`` outside 1..512.

    Example:
        >>> encoder = ImageEncoder(weights="random", dim=8)
        >>> encoder(np.zeros((2, 32, 32, 3), dtype=np.uint8)).shape
        (2, 8)
    """

    def __init__(
        self,
        *,
        weights: str = "auto",
        dim: int = DEFAULT_IMAGE_DIM,
        seed: int = 0,
        device: str = "cpu",
        threads: int = 1,
    ) -> None:

        if isinstance(dim, bool) or not 1 <= int(dim) <= RESNET_DIM:
            raise ValueError(f"image_dim must be an int in 1..{RESNET_DIM}, got {dim!r}.")
        self.dim = int(dim)
        self.seed = int(seed)
        if isinstance(threads, bool) or int(threads) < 0:
            raise ValueError(f"threads must be an int >= 0 (0: torch's setting), got {threads!r}.")
        self.threads = int(threads)
        self.weights_used = resolve_weights(weights)
        net = build_trunk(weights, self.seed, resolved=self.weights_used).eval().to(device)
        self.net = net.to(memory_format=torch.channels_last)
        self.device = device
        self.normalize = image_normalizer().to(device)
        self.projection: Any = None
        matrix = projection_matrix(self.dim, self.seed)
        if matrix is not None:
            self.projection = torch.as_tensor(matrix, dtype=torch.float32, device=device)
        self._local_threads = bool(self.threads) and str(device).startswith("cpu")

    def __call__(self, images: np.ndarray) -> np.ndarray:
        """Features of a batch of ``(B, H, W, 3)`` uint8 images: ``(B, dim)`` float32."""
        array = np.asarray(images)
        if array.ndim != 4 or array.shape[-1] != 3:
            raise ValueError(f"Expected (B, H, W, 3) images, actual shape: {array.shape}.")
        worker = _worker(self.threads) if self._local_threads else None
        if worker is not None:
            return worker.submit(self._forward, array).result()
        return self._forward(array)

    def _forward(self, array: np.ndarray) -> np.ndarray:

        with torch.inference_mode():
            batch = self.normalize(torch.as_tensor(array, device=self.device))
            features = self.net(batch.contiguous(memory_format=torch.channels_last))
            if self.projection is not None:
                features = features @ self.projection
            out: np.ndarray = features.cpu().numpy().astype(np.float32, copy=False)
        return out


_WORKERS: dict[int, ThreadPoolExecutor] = {}
_WORKERS_LOCK = threading.Lock()


def _reset_after_fork() -> None:
    """A forked child has none of its parent's threads: it starts its own workers."""
    global _WORKERS_LOCK
    _WORKERS.clear()
    _WORKERS_LOCK = threading.Lock()


os.register_at_fork(after_in_child=_reset_after_fork)


def _worker(threads: int) -> ThreadPoolExecutor | None:
    """One worker thread per thread count, whose torch thread count is ``threads``.

    ``None`` when the calling thread already uses ``threads`` (the forward pass runs inline).
    ``torch.set_num_threads`` sets the calling thread's OpenMP count and a process-wide value
    that a thread reads when it first uses torch; the worker sets its own count and reads it
    back (which fixes it for that thread), then the process-wide value is put back.
    """
    previous = torch.get_num_threads()
    if previous == threads:
        return None
    with _WORKERS_LOCK:
        if threads not in _WORKERS:

            def pin() -> int:
                torch.set_num_threads(threads)
                return int(torch.get_num_threads())

            executor = ThreadPoolExecutor(1, thread_name_prefix=f"transmask-encoder-{threads}")
            executor.submit(pin).result()
            torch.set_num_threads(previous)
            _WORKERS[threads] = executor
        return _WORKERS[threads]


def image_normalizer() -> Any:
    """A ``torch.nn.Module`` mapping ``(B, H, W, 3)`` 0..255 images to normalised ``(B, 3, H, W)``.

    ImageNet's mean and standard deviation per channel; uint8 or float input.
    """
    return _normalizer_class()()


@functools.cache
def _normalizer_class() -> type:

    class ImageNormalizer(torch.nn.Module):
        """``(B, H, W, 3)`` 0..255 -> ImageNet-normalised ``(B, 3, H, W)``."""

        mean: torch.Tensor
        std: torch.Tensor

        def __init__(self) -> None:
            super().__init__()
            mean, std = torch.as_tensor(_MEAN), torch.as_tensor(_STD)
            self.register_buffer("mean", mean.view(1, 3, 1, 1), persistent=False)
            self.register_buffer("std", std.view(1, 3, 1, 1), persistent=False)

        def forward(self, images: torch.Tensor) -> torch.Tensor:
            batch = images.permute(0, 3, 1, 2).float()
            return (batch / 255.0 - self.mean) / self.std

    return ImageNormalizer


def build_trunk(weights: str, seed: int, *, resolved: str | None = None) -> Any:
    """The torchvision ResNet-18 with ``fc`` removed (512 outputs), weights as ``weights`` says.

    Args:
        weights: ``"auto"``, ``"imagenet"``, ``"random"`` or a file path (module docstring).
        seed: Seed of the random initialisation.
        resolved: ``resolve_weights(weights)`` when the caller already has it.

    Raises:
        ValueError: As :func:`resolve_weights`, or for a file that does not load.
    """
    resnet18 = import_optional("torchvision.models", extra="visual").resnet18
    used = resolved or resolve_weights(weights)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(seed))
        net = resnet18(weights=None)
    if used == "imagenet":
        _load(net, imagenet_weights_file())
    elif used.startswith("file:"):
        _load(net, Path(used.removeprefix("file:")))
    elif weights == "auto":
        _warn_random_once()
    net.fc = torch.nn.Identity()
    return net


def projection_matrix(dim: int, seed: int) -> np.ndarray | None:
    """The fixed ``(512, dim)`` Gaussian projection (``None`` for ``dim == 512``).

    >>> projection_matrix(8, 0).shape
    (512, 8)
    """
    if int(dim) == RESNET_DIM:
        return None
    rng = np.random.default_rng(int(seed))
    matrix: np.ndarray = rng.standard_normal((RESNET_DIM, int(dim))) / np.sqrt(int(dim))
    return matrix


def _load(net: Any, path: Path) -> None:

    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        if not isinstance(state, dict):
            raise TypeError(f"expected a state_dict (a dict), got {type(state).__name__}")
        state = {k: v for k, v in state.items() if not k.startswith("fc.")}
        missing, unexpected = net.load_state_dict(state, strict=False)
        missing = [k for k in missing if not k.startswith("fc.")]
        if missing or unexpected:
            raise KeyError(f"missing keys {missing[:4]}, unexpected keys {unexpected[:4]}")
    except Exception as error:
        raise ValueError(
            f"The weights file {path} does not load into torchvision's resnet18 ({error}); "
            "pass a file saved with torch.save(resnet18().state_dict(), path)."
        ) from error


def _warn_random_once() -> None:
    global _WARNED_RANDOM
    if _WARNED_RANDOM:
        return
    _WARNED_RANDOM = True
    warnings.warn(
        "ResNet-18 ImageNet weights are not in torchvision's cache "
        f"({imagenet_weights_file()}), and nothing is downloaded: the image encoder uses a "
        "seeded random initialisation (recorded as image_weights='random'). Put the weights "
        "file there or pass image_weights=<path> for ImageNet features.",
        UserWarning,
        stacklevel=4,
    )


@functools.lru_cache(maxsize=4)
def get_encoder(
    weights: str, dim: int, seed: int, device: str = "cpu", threads: int = 1
) -> ImageEncoder:
    """A process-wide encoder per (weights, dim, seed, device, threads): scenes share it."""
    return ImageEncoder(weights=weights, dim=dim, seed=seed, device=device, threads=threads)
