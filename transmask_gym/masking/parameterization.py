"""Where the mask logits come from: a direct parameter, or the paper's MLP from a ones-vector.

- :data:`PARAMETERIZATIONS`: ``"direct"`` and ``"mlp"``.
- :class:`DirectMaskLogits`: an ``m x n`` parameter (``m`` rows, ``n`` state elements; the
  paper's mask is square, ``m = n``).
- :class:`MLPMaskLogits`: ``MLP(1_k) -> m*n`` logits (the paper's mask encoder).
- :func:`mask_parameter_count`: the parameter count of a configuration, before building it.
- :func:`build_mask_logits`: builds one, refusing configurations that cannot fit in memory.

Both give the same function class (a constant ``m x n`` matrix); the MLP is what the paper used,
the direct parameter is far cheaper at large ``n`` (at ``n = 1000`` the MLP's last layer alone
has ``hidden * n * n`` ~ 1e9 weights).

Example:
    >>> mask_parameter_count("direct", n=64)
    4096
    >>> mask_parameter_count("mlp", n=64, mlp_hidden=(32,), mlp_input_size=8)
    135456
    >>> mask_parameter_count("direct", n=64, rows=192)
    12288
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import torch
from torch import nn

from transmask_gym.checks import check_positive_int

__all__ = [
    "MAX_MASK_PARAMETERS",
    "PARAMETERIZATIONS",
    "DirectMaskLogits",
    "MLPMaskLogits",
    "build_mask_logits",
    "mask_parameter_count",
]

PARAMETERIZATIONS = ("direct", "mlp")
# About 1.2 GiB of float32 weights, before Adam's two moment buffers (x3 in training).
MAX_MASK_PARAMETERS = 300_000_000


class DirectMaskLogits(nn.Module):
    """An ``m x n`` logit matrix ``logit_scale * P``, initialised near ``init_diagonal * I``.

    Adam moves every parameter by about the learning rate per step, whatever its gradient's
    scale, so ``logit_scale`` acts as a learning-rate multiplier for the mask. It stands in for
    what the paper's MLP does implicitly: each logit there is a sum over ~1000 last-layer weights,
    so it moves ~1000 times faster than one directly trained logit.

    With ``init_diagonal = 0`` (the default) the rows start near uniform. A positive
    ``init_diagonal`` starts row ``i`` leaning on element ``i mod n`` (``z`` near ``s``, where
    plain BC starts), so every column is in use when the head begins to learn; the rows of
    irrelevant elements then move away only as fast as the head stops reading them.

    Args:
        n: State size (columns).
        init_std: Standard deviation of the random initial logits (independent of the scale).
        logit_scale: Multiplier between the parameter and the logits.
        init_diagonal: Initial logit of each row's own element, over the others' 0.
        rows: Rows ``m`` (``None``: ``n``).

    Example:
        >>> logits = DirectMaskLogits(3, init_std=0.0, init_diagonal=0.5)().detach()
        >>> logits.diagonal().tolist(), float(logits[0, 1])
        ([0.5, 0.5, 0.5], 0.0)
    """

    def __init__(
        self,
        n: int,
        init_std: float = 0.01,
        logit_scale: float = 30.0,
        init_diagonal: float = 0.0,
        rows: int | None = None,
    ) -> None:
        super().__init__()
        if not logit_scale > 0:
            raise ValueError(f"logit_scale must be positive, got {logit_scale!r}.")
        if not (init_std >= 0 and math.isfinite(init_std)):
            raise ValueError(f"init_std must be a finite number >= 0, got {init_std!r}.")
        if not math.isfinite(init_diagonal):
            raise ValueError(f"init_diagonal must be a finite number, got {init_diagonal!r}.")
        self.n = n
        self.rows = _rows(n, rows)
        self.logit_scale = float(logit_scale)
        own_element = torch.eye(n).repeat(-(-self.rows // n), 1)[: self.rows]
        start = torch.randn(self.rows, n) * init_std + own_element * init_diagonal
        self.weight = nn.Parameter(start / self.logit_scale)

    def forward(self) -> torch.Tensor:
        """Returns the ``(m, n)`` logits."""
        return self.weight * self.logit_scale


class MLPMaskLogits(nn.Module):
    """The paper's mask encoder: an MLP from the constant vector ``1_k`` to ``m*n`` logits.

    Args:
        n: State size (columns).
        hidden: Hidden layer widths (the paper's code: 1024 x 3).
        input_size: ``k``, the length of the ones-vector (the paper's code: ``k = n``).
        rows: Rows ``m`` (``None``: ``n``, the paper's square mask).
    """

    def __init__(
        self, n: int, hidden: Sequence[int], input_size: int, rows: int | None = None
    ) -> None:
        super().__init__()
        self.n = n
        self.rows = _rows(n, rows)
        layers: list[nn.Module] = []
        width = input_size
        for size in hidden:
            layers += [nn.Linear(width, size), nn.ReLU()]
            width = size
        layers.append(nn.Linear(width, self.rows * n))
        self.net = nn.Sequential(*layers)
        self.register_buffer("ones", torch.ones(input_size))

    def forward(self) -> torch.Tensor:
        """Returns the ``(m, n)`` logits."""
        return self.net(self.ones).view(self.rows, self.n)


def _rows(n: int, rows: int | None) -> int:
    return n if rows is None else check_positive_int("rows", rows)


def mask_parameter_count(
    parameterization: str,
    n: int,
    mlp_hidden: Sequence[int] = (),
    mlp_input_size: int | None = None,
    rows: int | None = None,
) -> int:
    """Number of trainable parameters of a mask configuration, computed without building it."""
    m = _rows(n, rows)
    if parameterization == "direct":
        return m * n
    if parameterization != "mlp":
        raise ValueError(
            f"Unknown parameterization {parameterization!r}; "
            f"choose one of {list(PARAMETERIZATIONS)}."
        )
    widths = [n if mlp_input_size is None else mlp_input_size, *mlp_hidden, m * n]
    return sum(a * b + b for a, b in itertools.pairwise(widths))


def build_mask_logits(
    parameterization: str,
    n: int,
    *,
    mlp_hidden: Sequence[int] = (1024, 1024, 1024),
    mlp_input_size: int | None = None,
    init_std: float = 0.01,
    logit_scale: float = 30.0,
    init_diagonal: float = 0.0,
    rows: int | None = None,
    max_parameters: int = MAX_MASK_PARAMETERS,
) -> nn.Module:
    """Builds the logit module, refusing configurations too large to train.

    Args:
        parameterization: ``"direct"`` or ``"mlp"``.
        n: State size.
        mlp_hidden: Hidden widths of the MLP.
        mlp_input_size: ``k``; ``None`` means ``k = n`` as in the paper's code.
        init_std: Initial logit noise of the direct parameter.
        logit_scale: Learning-rate multiplier of the direct parameter (:class:`DirectMaskLogits`).
        init_diagonal: Initial diagonal logit of the direct parameter.
        rows: Rows ``m`` of the mask (``None``: ``n``).
        max_parameters: Refuse configurations with more trainable parameters than this.

    Raises:
        ValueError: For an unknown parameterization or a configuration over ``max_parameters``.
    """
    count = mask_parameter_count(parameterization, n, mlp_hidden, mlp_input_size, rows)
    if count > max_parameters:
        raise ValueError(
            f"A {parameterization!r} mask for n={n} ({_rows(n, rows)} rows) has {count:,} "
            f"parameters (~{count * 4 * 3 / 2**30:.1f} GiB with Adam's state), over the limit "
            f"of {max_parameters:,}. Use parameterization='direct' "
            f"({_rows(n, rows) * n:,} parameters), smaller mlp_hidden or fewer rows, or raise "
            "max_mask_parameters if you really have the memory."
        )
    if parameterization == "direct":
        return DirectMaskLogits(
            n, init_std=init_std, logit_scale=logit_scale, init_diagonal=init_diagonal, rows=rows
        )
    return MLPMaskLogits(
        n, tuple(mlp_hidden), n if mlp_input_size is None else mlp_input_size, rows=rows
    )
