"""Several coordinate sets of one quantity combined: the mean and its uncertainty (GUM).

Each set is reduced alone; a quantity (a ϑ, a distance, a centre, the marks) is then a
row per set with what it depends on: the set's coordinates (independent between sets,
Type B from the stated coordinate uncertainty), and the comparator's scale and squareness
(common to all sets). The mean of n sets has

- from the coordinates: ``Σ_k Cov_k / n²`` (Type B);
- from the scatter of the sets: ``S / n``, S the sample covariance (Type A, n ≥ 2);
- from the comparator: the *mean* sensitivity times u(m) and u(δ), since one error of the
  correction enters every set, with the sign its position gives it.

The coordinate component and the scatter evaluate the same random effect (the setting of
the comparator on the marks), so only the larger enters u_c, as for the superposition
sets of ``fiducial.md``; the budget lists both.

Arrays carry any leading axes (many sessions at once) before the set axis: values are
``[..., n, d]``, covariances ``[..., n, d, d]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PerSet:
    """One quantity of dimension d as each of n sets measured it.

    ``values[..., n, d]``; ``coordinate_cov[..., n, d, d]`` from the set's coordinates;
    ``per_scale_ppm[..., n, d]`` = ∂/∂m (per ppm), ``per_squareness_rad`` = ∂/∂δ.
    """

    values: Array
    coordinate_cov: Array
    per_scale_ppm: Array
    per_squareness_rad: Array

    def turned(self, rotation: Array) -> PerSet:
        """The same vectors (d = 2) turned by each set's ``rotation[..., n, 2, 2]``."""
        return PerSet(
            np.einsum("...ij,...j->...i", rotation, self.values),
            np.einsum("...ij,...jk,...lk->...il", rotation, self.coordinate_cov, rotation),
            np.einsum("...ij,...j->...i", rotation, self.per_scale_ppm),
            np.einsum("...ij,...j->...i", rotation, self.per_squareness_rad),
        )

    def __sub__(self, other: PerSet) -> PerSet:
        """The difference of two quantities measured on disjoint marks (independent)."""
        return PerSet(
            self.values - other.values,
            self.coordinate_cov + other.coordinate_cov,
            self.per_scale_ppm - other.per_scale_ppm,
            self.per_squareness_rad - other.per_squareness_rad,
        )


def from_jacobian(
    values: Array,
    jacobian: Array,
    correction: Array,
    coordinate_u_mm: float,
    d_scale: Array,
    d_squareness: Array,
) -> PerSet:
    """A :class:`PerSet` from ``values[..., d]`` and ``jacobian[..., d, marks, 2]``.

    The Jacobian is by the corrected coordinates P; ``correction`` is ``∂P/∂R`` (2 × 2),
    ``d_scale``/``d_squareness[..., marks, 2]`` are ``∂P/∂m`` and ``∂P/∂δ`` of those marks.
    ``Cov = u² · (J·∂P/∂R)(J·∂P/∂R)ᵀ``: each read coordinate independent with ``u``.
    """
    by_reading = jacobian @ correction
    return PerSet(
        values,
        coordinate_u_mm**2 * np.einsum("...dje,...fje->...df", by_reading, by_reading),
        np.einsum("...djc,...jc->...d", jacobian, d_scale),
        np.einsum("...djc,...jc->...d", jacobian, d_squareness),
    )


@dataclass(frozen=True)
class Combined:
    """The mean of the sets, ``[..., d]``, and what its uncertainty is made of."""

    mean: Array
    coordinate_cov: Array
    scatter_cov: Array | None
    per_scale_ppm: Array
    per_squareness_rad: Array


def combine(quantity: PerSet) -> Combined:
    n = quantity.values.shape[-2]
    mean = quantity.values.mean(axis=-2)
    scatter = None
    if n >= 2:
        centred = quantity.values - mean[..., None, :]
        scatter = np.einsum("...ni,...nj->...ij", centred, centred) / ((n - 1) * n)
    return Combined(
        mean=mean,
        coordinate_cov=quantity.coordinate_cov.sum(axis=-3) / n**2,
        scatter_cov=scatter,
        per_scale_ppm=quantity.per_scale_ppm.mean(axis=-2),
        per_squareness_rad=quantity.per_squareness_rad.mean(axis=-2),
    )


@dataclass(frozen=True)
class Parts:
    """The standard uncertainties of one scalar (a quantity along a direction), by source.

    Arrays of the leading shape (0-d for one session).
    """

    coordinates: Array
    scatter: Array | None
    scale: Array
    squareness: Array
    principal_point: float = 0.0

    @property
    def scatter_wins(self) -> NDArray[np.bool_]:
        if self.scatter is None:
            return np.zeros_like(self.coordinates, dtype=bool)
        result: NDArray[np.bool_] = self.scatter > self.coordinates
        return result

    @property
    def random(self) -> Array:
        if self.scatter is None:
            return self.coordinates
        return np.maximum(self.coordinates, self.scatter)

    @property
    def total(self) -> Array:
        result: Array = np.sqrt(
            self.random**2 + self.scale**2 + self.squareness**2 + self.principal_point**2
        )
        return result


def _along(cov: Array, g: Array) -> Array:
    result: Array = np.sqrt(np.maximum(np.einsum("...i,...ij,...j->...", g, cov, g), 0.0))
    return result


def parts(
    combined: Combined,
    direction: ArrayLike,
    scale_error_u_ppm: float,
    squareness_u_rad: float,
    principal_point_u: float = 0.0,
) -> Parts:
    """The parts of ``u(g · q̄)`` for unit vectors ``g[..., d]`` (``[1.0]`` for a scalar).

    ``principal_point_u`` is added for an offset from the principal point: that point's
    standard uncertainty per coordinate, isotropic, so the same along any direction.
    """
    g = np.asarray(direction, dtype=np.float64)
    return Parts(
        coordinates=_along(combined.coordinate_cov, g),
        scatter=None if combined.scatter_cov is None else _along(combined.scatter_cov, g),
        scale=np.abs((g * combined.per_scale_ppm).sum(axis=-1)) * scale_error_u_ppm,
        squareness=np.abs((g * combined.per_squareness_rad).sum(axis=-1)) * squareness_u_rad,
        principal_point=principal_point_u,
    )


def radial_parts(
    combined: Combined,
    vector: Array,
    scale_error_u_ppm: float,
    squareness_u_rad: float,
    principal_point_u: float = 0.0,
) -> tuple[Array, Parts, Parts, Parts]:
    """The length of ``vector[..., 2]`` (a mean, or an offset of it) and the parts of its u
    along x, along y and along itself.

    The radial u is first order along the vector's direction ``g = v/|v|``; at zero
    length, where there is no direction, it is the larger of the two components'. For a
    length below about twice its u the first order understates the spread of ``|v|``
    (a Rice distribution); the criteria judge offsets far larger than that.
    """
    x_axis, y_axis = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    args = (scale_error_u_ppm, squareness_u_rad, principal_point_u)
    along_x = parts(combined, x_axis, *args)
    along_y = parts(combined, y_axis, *args)
    length = np.hypot(vector[..., 0], vector[..., 1])
    fallback = np.where((along_x.total >= along_y.total)[..., None], x_axis, y_axis)
    safe = np.where(length > 0.0, length, 1.0)[..., None]
    direction = np.where((length > 0.0)[..., None], vector / safe, fallback)
    return length, along_x, along_y, parts(combined, direction, *args)


def expanded_components(
    combined: Combined, scale_error_u_ppm: float, squareness_u_rad: float, coverage: float
) -> Array:
    """U of each component of the mean, axis by axis, as :func:`parts` gives it."""
    random = np.diagonal(combined.coordinate_cov, axis1=-2, axis2=-1)
    if combined.scatter_cov is not None:
        random = np.maximum(random, np.diagonal(combined.scatter_cov, axis1=-2, axis2=-1))
    result: Array = coverage * np.sqrt(
        random
        + (combined.per_scale_ppm * scale_error_u_ppm) ** 2
        + (combined.per_squareness_rad * squareness_u_rad) ** 2
    )
    return result


def own_standard_uncertainty(
    quantity: PerSet, scale_error_u_ppm: float, squareness_u_rad: float
) -> Array:
    """Each set's own u of a scalar quantity (d = 1): its coordinates and the comparator."""
    result: Array = np.sqrt(
        quantity.coordinate_cov[..., 0, 0]
        + (quantity.per_scale_ppm[..., 0] * scale_error_u_ppm) ** 2
        + (quantity.per_squareness_rad[..., 0] * squareness_u_rad) ** 2
    )
    return result
