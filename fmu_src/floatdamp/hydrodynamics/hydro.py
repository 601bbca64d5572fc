"""Linear potential-flow coefficients: one labelled dataset, one way to read it.

The dataset follows Capytaine's layout:

* coordinates ``omega`` (rad/s; may include the limits 0 and inf), ``radiating_dof`` and
  ``influenced_dof`` (``"Surge"``, ``"Heave"``, ``"Pitch"``);
* ``added_mass`` (kg, kg m, kg m^2) and ``radiation_damping`` (the same per second), dims
  ``(omega, radiating_dof, influenced_dof)``: the force on ``influenced_dof`` due to the
  motion of ``radiating_dof`` is ``-A[i, j] q_j'' - B[i, j] q_j'``;
* ``hydrostatic_stiffness`` (N/m, N, N m/rad), dims ``(influenced_dof, radiating_dof)``:
  water-plane and buoyancy terms only, as WAMIT ``.hst`` gives them (no body weight);
* optionally ``added_mass_infinite_frequency``, dims ``(radiating_dof, influenced_dof)``:
  Capytaine's ``omega = inf`` solve. It is a variable of its own rather than an
  ``omega = inf`` entry so that ``omega`` holds only finite solves that can be interpolated
  (xarray's ``interp``, PCHIP) without special cases. Data read from WAMIT keep PER = 0 as
  an ``omega = inf`` entry (and PER = -1 as ``omega = 0``); every reader here accepts both;
* optionally the Cummins radiation state space ``radiation_ss_A`` (``ss_state, ss_state_in``),
  ``radiation_ss_B`` (``ss_state, radiating_dof``), ``radiation_ss_C``
  (``influenced_dof, ss_state``), fitted by :mod:`floatdamp.hydrodynamics.radiation`, about
  the dataset's reference point, with the fit's orders, errors, band and tools as
  attributes of ``radiation_ss_A``;
* attributes ``reference_point`` (x, y, z in m, the point the rotational DOFs are about),
  ``rho``, ``g``, ``water_depth`` and provenance.

Every consumer asks :meth:`HydroTable.coefficients` for ``A, B, K`` about the CG at one
frequency, or :meth:`HydroTable.infinite_frequency_added_mass` and
:meth:`HydroTable.radiation_state_space` for Cummins radiation about the CG; no one else
reads the files.

Reference-point change (planar, small motion). Let the DOFs about point P be
``qP = (xP, zP, th)`` and about O be ``qO``. A rigid body gives
``qO = T qP`` with ``T = [[1, 0, dz], [0, 1, -dx], [0, 0, 1]]``, ``dx = xO - xP``,
``dz = zO - zP`` (see :mod:`floatdamp.platform` for the pitch sign). Virtual work gives the
generalised forces ``FP = T^T FO``, so added mass and damping transform as
``XP = T^T XO T``. The buoyancy-only stiffness is not in equilibrium by itself (its net
force is the buoyancy rho g V), so it picks up the geometric term of that force:

    KP = T^T KO T - rho g V (zP - zO) e55,

which is the classic ``C55 = rho g (Iwp + V (zB - zP))`` about any P.

Pitch restoring with its gravity term. The system weight m1 g acts at the CG, so about
the CG it has no moment and the total pitch restoring is the metacentric one,
``C55 = rho g (Iwp + V (zB - zG)) = rho g V GM_L``. About the still-water line the same
quantity reads ``rho g (Iwp + V zB) - rho g V zG``: the WAMIT ``.hst`` value plus the
gravity-like term ``-rho g V zG`` (+1.38e9 N m/rad for OC4). The displaced weight rho g V is
used, i.e. the floating system is taken to be in static equilibrium; OC4's excess buoyancy
(rho V - m1 = 1.9e5 kg) is held by the mooring pretension. Writing the weight term with m1
instead (as OpenFAST does about the SWL) would give a 1.9 % smaller C55 about the CG.
The linearised mooring is given about the SWL and moved by congruence.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import FloatdampInputError, check_range
from ..mechanics._generated.reference_point import rigid_transform
from ..platform import OC4, Platform, platform_data
from .radiation import INF_ADDED_MASS, RadiationStateSpace, dataset_arrays

#: Dataset variable of the wave excitation (written by :mod:`floatdamp.hydrodynamics.bem`).
EXCITATION = "excitation_force"

DOFS = ("Surge", "Heave", "Pitch")
#: The DOF indices of surge, heave, pitch among the 6 rigid-body DOFs (0-based).
PLANAR_6DOF_INDEX = (0, 2, 4)

DATA_DIR = Path(__file__).resolve().parent.parent / "data"
#: The Capytaine dataset shipped with floatdamp (produced by ``floatdamp hydro compute``).
SHIPPED_DATASET = DATA_DIR / "oc4_capytaine.nc"

# OC4 DeepCwind linearised mooring stiffness about the SWL reference point at the
# undisplaced position (N/m, N/rad, N m/rad), planar part (surge, heave, pitch) of
# Robertson et al. 2014, NREL/TP-5000-60601, Eq. 5-15 (F = -K x). A positive surge pulls
# the upwind line taut and gives a positive pitch moment, hence the negative K15.
OC4_MOORING_STIFFNESS_SWL = np.array(platform_data()["mooring"]["stiffness_swl"]["rows"])


def make_dataset(omega, added_mass, radiation_damping, hydrostatic_stiffness, *,
                 reference_point=(0.0, 0.0, 0.0), rho=1025.0, g=9.80665,
                 water_depth=np.inf, **attrs):
    """Build the labelled dataset from arrays.

    Args:
        omega: (n,) angular frequencies, rad/s, ascending (0 and inf allowed).
        added_mass, radiation_damping: (n, 3, 3) indexed [omega, radiating, influenced].
        hydrostatic_stiffness: (3, 3) indexed [influenced, radiating].
        reference_point: (x, y, z) of the point rotations are about, m.
    """
    import xarray as xr

    omega = np.asarray(omega, dtype=float)
    order = np.argsort(omega)
    coords = {"omega": omega[order], "radiating_dof": list(DOFS), "influenced_dof": list(DOFS)}
    ds = xr.Dataset(
        {
            "added_mass": (("omega", "radiating_dof", "influenced_dof"),
                           np.asarray(added_mass, float)[order]),
            "radiation_damping": (("omega", "radiating_dof", "influenced_dof"),
                                  np.asarray(radiation_damping, float)[order]),
            "hydrostatic_stiffness": (("influenced_dof", "radiating_dof"),
                                      np.asarray(hydrostatic_stiffness, float)),
        },
        coords=coords,
    )
    ds["omega"].attrs.update(units="rad/s", long_name="angular frequency")
    ds["added_mass"].attrs["units"] = "kg, kg m, kg m^2"
    ds["radiation_damping"].attrs["units"] = "kg/s, kg m/s, kg m^2/s"
    ds["hydrostatic_stiffness"].attrs["units"] = "N/m, N, N m/rad (no body weight)"
    ds.attrs.update(reference_point=list(map(float, reference_point)), rho=float(rho),
                    g=float(g), water_depth=float(water_depth), **attrs)
    return ds


def load_dataset(path=None):
    """Open a floatdamp hydro dataset (NetCDF). ``None`` gives the shipped Capytaine one."""
    import xarray as xr

    path = Path(path) if path is not None else SHIPPED_DATASET
    if not path.exists():
        raise FloatdampInputError("hydro dataset", str(path), "an existing NetCDF file")
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    ds.attrs["reference_point"] = [float(v) for v in np.atleast_1d(ds.attrs["reference_point"])]
    return ds


def transform_matrix(from_point, to_point) -> np.ndarray:
    """``T`` such that DOFs about ``from_point`` equal ``T @`` DOFs about ``to_point``
    (:mod:`floatdamp.mechanics.reference_point`).

    Points are (x, y, z) or (x, z) in metres; only x and z matter for planar motion.
    """
    fp = np.asarray(from_point, float)
    tp = np.asarray(to_point, float)
    fx, fz = (fp[0], fp[-1])
    tx, tz = (tp[0], tp[-1])
    return np.array(rigid_transform(fx - tx, fz - tz), float).reshape(3, 3)


def displaced_volume(attrs, default: float = OC4.displaced_volume) -> float:
    """Displaced volume (m^3) recorded with the data, else the platform's."""
    return float(attrs.get("displaced_volume_m3", default))


def at_reference_point(ds, point):
    """Return a copy of ``ds`` with every matrix expressed about ``point`` (x, y, z)."""
    point = [float(v) for v in point]
    T = transform_matrix(ds.attrs["reference_point"], point)
    out = ds.copy(deep=True)
    for name in ("added_mass", "radiation_damping"):
        # stored [omega, radiating j, influenced i]: transpose to [i, j], transform, back
        X = np.swapaxes(ds[name].values, 1, 2)
        Xn = np.einsum("ki,wkl,lj->wij", T, X, T)
        out[name].values = np.swapaxes(Xn, 1, 2)
    if INF_ADDED_MASS in ds:
        X = ds[INF_ADDED_MASS].transpose("radiating_dof", "influenced_dof").values.T
        out[INF_ADDED_MASS] = (("radiating_dof", "influenced_dof"), (T.T @ X @ T).T)
        out[INF_ADDED_MASS].attrs.update(ds[INF_ADDED_MASS].attrs)
    ss = RadiationStateSpace.from_dataset(ds)
    if ss is not None:
        out = ss.transformed(T, point).to_dataset(out)
    K = T.T @ ds["hydrostatic_stiffness"].values @ T
    K[2, 2] -= ds.attrs["rho"] * ds.attrs["g"] * displaced_volume(ds.attrs) * (
        point[-1] - ds.attrs["reference_point"][-1])
    out["hydrostatic_stiffness"].values = K
    out.attrs["reference_point"] = point
    return out


class HydroTable:
    """The dataset's numbers as plain numpy arrays, for the FMUs and the hot paths.

    Attributes:
        omega: (n,) finite non-zero frequencies, rad/s, ascending.
        A, B: (n, 3, 3) added mass and radiation damping, indexed [omega, i, j]
            (force on i from motion of j).
        K: (3, 3) water-plane and buoyancy stiffness [i, j], no body weight.
        reference_point: (3,) point the rotations are about (m).
        A_inf: (3, 3) infinite-frequency added mass [i, j], or None when the data has none.
        X: (n, 3) complex wave excitation per metre of amplitude about ``reference_point``,
            heading 0, in the dataset's (Capytaine's) convention, or None.
        radiation: the stored Cummins state-space fit about ``reference_point``
            (:class:`~floatdamp.hydrodynamics.radiation.RadiationStateSpace`), or None.
    """

    def __init__(self, omega, A, B, K, reference_point, attrs=None, A_inf=None,
                 radiation=None, X=None):
        self.omega = np.asarray(omega, float)
        self.A = np.asarray(A, float)
        self.B = np.asarray(B, float)
        self.K = np.asarray(K, float)
        self.reference_point = np.asarray(reference_point, float)
        self.attrs = dict(attrs or {})
        self.A_inf = None if A_inf is None else np.asarray(A_inf, float)
        self.radiation = radiation
        self.X = None if X is None else np.asarray(X, complex).reshape(len(self.omega), 3)
        self._interp = None

    @classmethod
    def from_dataset(cls, ds) -> "HydroTable":
        w, A, B, A_inf = dataset_arrays(ds)
        attrs = {k: v for k, v in ds.attrs.items()
                 if isinstance(v, (str, int, float, np.floating, np.integer))}
        X = None
        if EXCITATION in ds:
            E = ds[EXCITATION].sel(influenced_dof=list(DOFS)).transpose(
                "omega", "influenced_dof", "complex")
            E = E.sel(omega=w).values
            X = E[..., 0] + 1j * E[..., 1]
        return cls(w, A, B, ds["hydrostatic_stiffness"].values, ds.attrs["reference_point"],
                   attrs, A_inf, RadiationStateSpace.from_dataset(ds), X)

    def to_npz(self, path) -> None:
        extra = {} if self.A_inf is None else {"A_inf": self.A_inf}
        if self.radiation is not None:
            extra.update(self.radiation.to_arrays())
        if self.X is not None:
            extra.update(X_re=self.X.real, X_im=self.X.imag)
        np.savez(path, omega=self.omega, A=self.A, B=self.B, K=self.K,
                 reference_point=self.reference_point,
                 source=str(self.attrs.get("source", "")),
                 displaced_volume_m3=displaced_volume(self.attrs), **extra)

    @classmethod
    def from_npz(cls, path) -> "HydroTable":
        with np.load(path) as z:
            return cls(z["omega"], z["A"], z["B"], z["K"], z["reference_point"],
                       {"source": str(z["source"]),
                        "displaced_volume_m3": float(z["displaced_volume_m3"])},
                       z["A_inf"] if "A_inf" in z else None,
                       RadiationStateSpace.from_arrays(z),
                       z["X_re"] + 1j * z["X_im"] if "X_re" in z else None)

    def _to_cg(self, platform: Platform) -> np.ndarray:
        """``T`` with DOFs about the reference point ``= T @`` DOFs about the CG."""
        return transform_matrix(self.reference_point, (0.0, 0.0, platform.zG))

    def infinite_frequency_added_mass(self, platform: Platform = OC4) -> np.ndarray:
        """``A_inf`` about the system CG, (3, 3) [i, j] (kg, kg m, kg m^2), symmetrised.

        Raises FloatdampInputError when the data has no infinite-frequency limit.
        """
        if self.A_inf is None:
            raise FloatdampInputError(
                "hydro data", self.attrs.get("source", "?"),
                "data with the infinite-frequency added mass (Capytaine omega = inf: "
                "python -m floatdamp.hydrodynamics.bem --infinite-frequency FILE; WAMIT PER = 0)")
        T = self._to_cg(platform)
        return symmetrise(T.T @ self.A_inf @ T)

    def radiation_state_space(self, platform: Platform = OC4) -> RadiationStateSpace:
        """The Cummins memory ``x' = A x + B q'``, ``F_mem = C x`` about the system CG.

        The fit stored with the data is used; data without one (user WAMIT files) but with an
        infinite-frequency limit are fitted on the fly from their own frequencies
        (:func:`~floatdamp.hydrodynamics.radiation.fit_kernel`, needs scikit-rf; cached on
        this table). The transformation to the CG is the ``T`` of :meth:`coefficients`.
        Raises FloatdampInputError when the data has no infinite-frequency limit, or when
        no fit meets the tolerance.
        """
        if self.radiation is None:
            self.infinite_frequency_added_mass(platform)  # raises without A_inf
            from .radiation import fit_kernel

            T = self._to_cg(platform)
            self.radiation = fit_kernel(self.omega, self.A, self.B, self.A_inf,
                                        reference_point=tuple(self.reference_point),
                                        check_transforms={f"(0, 0, {platform.zG:g})": T})
        return self.radiation.transformed(self._to_cg(platform), (0.0, 0.0, platform.zG))

    def excitation(self, omega, platform: Platform = OC4) -> np.ndarray:
        """Wave excitation per metre of amplitude about the system CG, heading 0:
        (len(omega), 3) complex [omega, (F_surge N/m, F_heave N/m, M_pitch N m/m)], WAMIT's
        convention: a wave ``a cos(omega t)`` at the origin gives the load
        ``Re(X a exp(i omega t))`` (the conjugate of the stored Capytaine value).

        Real and imaginary parts are interpolated linearly between the data's frequencies
        (the native FMU does the same); ``omega`` must lie inside them. Raises
        FloatdampInputError when the data has no excitation.
        """
        if self.X is None:
            raise FloatdampInputError(
                "hydro data", self.attrs.get("source", "?"),
                "data with the wave excitation (python -m floatdamp.hydrodynamics.bem "
                "FILE --excitation)")
        w = np.atleast_1d(np.asarray(omega, float))
        lo, hi = self.frequency_range
        if w.size and not (np.all(np.isfinite(w)) and w.min() >= lo and w.max() <= hi):
            raise FloatdampInputError("omega", omega, f"[{lo:g}, {hi:g}] rad/s (the data)")
        Xw = np.conj(self.X)
        Xi = np.column_stack([np.interp(w, self.omega, Xw[:, i].real)
                              + 1j * np.interp(w, self.omega, Xw[:, i].imag) for i in range(3)])
        T = self._to_cg(platform)
        return Xi @ T  # generalised force about the CG: T^T F for each row

    @property
    def frequency_range(self) -> tuple[float, float]:
        """(lowest, highest) frequency of the data, rad/s."""
        return float(self.omega[0]), float(self.omega[-1])

    def interpolate(self, omega: float):
        """``(A, B)`` at ``omega`` (rad/s), each (3, 3) [i, j].

        Monotone cubic (PCHIP) interpolation; ``omega`` must lie inside the data's range.
        """
        lo, hi = self.frequency_range
        omega = check_range("omega", omega, lo, hi)
        if self._interp is None:
            from scipy.interpolate import PchipInterpolator

            self._interp = (PchipInterpolator(self.omega, self.A, axis=0),
                            PchipInterpolator(self.omega, self.B, axis=0))
        return self._interp[0](omega), self._interp[1](omega)

    def coefficients(self, omega: float, platform: Platform = OC4, *, mooring: bool = False,
                     extra_damping=None):
        """Constant-coefficient hydrodynamics about the system CG: ``(A, B, K)``, each (3, 3).

        Args:
            omega: frequency at which A and B are taken, rad/s.
            platform: mass and CG of the system.
            mooring: add the OC4 linearised mooring stiffness (off in the study).
            extra_damping: optional (3, 3) extra linear damping about the CG.

        ``K`` is the restoring about the CG (module docstring): the buoyancy stiffness moved
        to the CG with its geometric term (the weight has no moment there), plus the mooring.
        """
        A, B = self.interpolate(omega)
        ref = self.reference_point
        cg = (0.0, 0.0, platform.zG)
        T = transform_matrix(ref, cg)
        A, B, K = (T.T @ X @ T for X in (A, B, self.K))
        V = displaced_volume(self.attrs, platform.displaced_volume)
        K[2, 2] -= platform.rho * platform.g * V * (platform.zG - ref[-1])
        if mooring:
            T_sw = transform_matrix((0.0, 0.0, 0.0), cg)
            K = K + T_sw.T @ OC4_MOORING_STIFFNESS_SWL @ T_sw
        A, B, K = (symmetrise(X) for X in (A, B, K))
        if extra_damping is not None:
            extra = np.asarray(extra_damping, float)
            if extra.shape != (3, 3) or not np.all(np.isfinite(extra)):
                raise FloatdampInputError("extra_damping", extra_damping,
                                          "a finite 3x3 matrix")
            B = B + symmetrise(extra)
        return A, B, K


def symmetrise(X: np.ndarray) -> np.ndarray:
    """Symmetric part of a (3, 3) matrix: BEM panel noise makes A_ij and A_ji differ
    at the 1e-5 level; reciprocity says they are equal, and energy conservation needs it."""
    return 0.5 * (X + X.T)


def as_table(hydro=None) -> HydroTable:
    """A HydroTable from a table, a dataset, a path (NetCDF or npz) or ``None`` (shipped)."""
    if hydro is None:
        return shipped_table()
    if isinstance(hydro, HydroTable):
        return hydro
    if isinstance(hydro, (str, Path)):
        if str(hydro).endswith(".npz"):
            return HydroTable.from_npz(hydro)
        return HydroTable.from_dataset(load_dataset(hydro))
    return HydroTable.from_dataset(hydro)


def coefficients(hydro=None, omega: float = 0.36, platform: Platform = OC4, **kwargs):
    """``(A, B, K)`` about the CG at ``omega``; see :meth:`HydroTable.coefficients`."""
    return as_table(hydro).coefficients(omega, platform, **kwargs)


_SHIPPED = None
#: Compact numpy copy of the shipped dataset, written by the FMU build (no xarray needed).
SHIPPED_TABLE = DATA_DIR / "oc4_capytaine.npz"


def _cache_path() -> Path:
    """npz copy of the shipped NetCDF in the user cache (keyed by the file's content hash),
    so that a fresh process (a worker, an FMU build) needs neither xarray nor h5py."""
    import hashlib
    import os

    digest = hashlib.sha256(SHIPPED_DATASET.read_bytes()).hexdigest()[:16]
    root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "floatdamp"
    return root / f"oc4_capytaine-{digest}.npz"


def shipped_table() -> HydroTable:
    """The shipped Capytaine coefficients (cached; read from npz when present)."""
    global _SHIPPED
    if _SHIPPED is None:
        if SHIPPED_TABLE.exists():  # inside an FMU
            _SHIPPED = HydroTable.from_npz(SHIPPED_TABLE)
            return _SHIPPED
        cache = _cache_path()
        if cache.exists():
            _SHIPPED = HydroTable.from_npz(cache)
        else:
            _SHIPPED = HydroTable.from_dataset(load_dataset())
            try:
                cache.parent.mkdir(parents=True, exist_ok=True)
                tmp = cache.with_suffix(f".{os.getpid()}.npz")
                _SHIPPED.to_npz(tmp)
                os.replace(tmp, cache)
            except OSError:
                pass  # a read-only home only costs the NetCDF read next time
    return _SHIPPED
