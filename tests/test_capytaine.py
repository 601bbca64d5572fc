"""The shipped Capytaine dataset and the BEM pipeline that made it."""
import numpy as np
import pytest

from floatdamp.hydrodynamics.hydro import DOFS, HydroTable


def test_shipped_dataset_is_labelled_like_capytaine(shipped_ds):
    assert list(shipped_ds["radiating_dof"].values) == list(DOFS)
    assert list(shipped_ds["influenced_dof"].values) == list(DOFS)
    assert shipped_ds["added_mass"].dims == ("omega", "radiating_dof", "influenced_dof")
    assert shipped_ds.attrs["reference_point"] == [0.0, 0.0, 0.0]
    assert shipped_ds.attrs["water_depth"] == 200.0
    for key in ("source", "created", "command", "mesh_panel_size_m", "mesh_nb_faces",
                "mesh_pontoons", "mesh_braces"):
        assert key in shipped_ds.attrs
    assert "Capytaine" in shipped_ds.attrs["source"]
    w = shipped_ds["omega"].values
    assert w.min() <= 0.2 and w.max() >= 1.0


def test_added_mass_near_resonance_within_3_percent_of_wamit(shipped_ds, wamit_ds):
    cap, wam = HydroTable.from_dataset(shipped_ds), HydroTable.from_dataset(wamit_ds)
    checked = 0
    for w in cap.omega[(cap.omega >= 0.2 - 1e-9) & (cap.omega <= 1.0 + 1e-9)]:
        Ac, _ = cap.interpolate(w)
        Aw, _ = wam.interpolate(w)
        for i in range(3):
            assert abs(Ac[i, i] / Aw[i, i] - 1) < 0.03, (w, i, Ac[i, i], Aw[i, i])
            checked += 1
    assert checked >= 30


def test_hydrostatics_match_wamit_hst(shipped_ds, wamit_ds):
    Kc = shipped_ds["hydrostatic_stiffness"].values
    Kw = wamit_ds["hydrostatic_stiffness"].values
    assert Kc[1, 1] == pytest.approx(Kw[1, 1], rel=0.005)  # rho g Awp, braces included
    assert Kc[2, 2] == pytest.approx(Kw[2, 2], rel=0.005)  # rho g (Iwp + V zB)
    assert shipped_ds.attrs["displaced_volume_m3"] == pytest.approx(13917.0, rel=0.002)


def test_radiation_damping_is_positive_semidefinite(any_ds):
    """Radiation carries energy away at every frequency (to BEM accuracy: the surge-pitch
    coupling at very low frequency is panel noise at 1e-5 of the largest entry)."""
    B = np.swapaxes(any_ds["radiation_damping"].values, 1, 2)
    for Bw in B:
        assert np.all(np.linalg.eigvalsh(0.5 * (Bw + Bw.T)) >= -1e-4 * np.abs(Bw).max())
        assert np.all(np.diag(Bw) >= 0)


def test_bem_pipeline_runs_capytaine_on_a_coarse_mesh(tmp_path):
    """`floatdamp hydro compute` end to end on a coarse mesh (real Capytaine solve)."""
    pytest.importorskip("capytaine")
    from floatdamp.harness.cli import main
    from floatdamp.hydrodynamics.hydro import load_dataset

    out = tmp_path / "coarse.nc"
    rc = main(["hydro", "compute", "--out", str(out), "--panel-size", "5", "--omega-min",
               "0.5", "--omega-step", "1.0", "--omega-max", "1.0", "--quiet"])
    assert rc == 0
    ds = load_dataset(out)
    assert ds.sizes["omega"] == 1 and ds.attrs["mesh_panel_size_m"] == 5.0
    A = ds["added_mass"].values[0]
    # heave added mass of the coarse hull within 15 % of the WAMIT value at 0.5 rad/s
    assert A[1, 1] == pytest.approx(1.524e7, rel=0.15)
    assert np.all(np.diag(A) > 0)
    # the omega = inf solve comes with it (WAMIT PER = 0: A33 = 1.470e7 kg), not in omega
    A_inf = ds["added_mass_infinite_frequency"].values
    assert A_inf[1, 1] == pytest.approx(1.470e7, rel=0.15)
    assert np.all(np.isfinite(ds["omega"].values))
    assert "omega = inf" in ds.attrs["history"]
    assert "radiation_ss_A" not in ds  # one frequency is too few for a fit
