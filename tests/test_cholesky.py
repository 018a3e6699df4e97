"""Tests of Cholesky coordinates: the mass matrix is the identity in p, the transformation and its inverse, the
invariance of kinetic energy and virtual work, and the explicit run in p against the library's explicit scheme."""
import functools

import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.app.cases import soft_pendulum
from ancf_fem.solvers.cholesky import CholeskyCoordinates, cholmod_available, solve_explicit_p

BACKENDS = [pytest.param("cholmod", marks=pytest.mark.skipif(not cholmod_available(), reason="no scikit-sparse")),
            "superlu", "dense"]


@functools.lru_cache(maxsize=None)
def pendulum(elements: int = 8):
    return soft_pendulum(elements)


@functools.lru_cache(maxsize=None)
def frame():
    """Two beams at a right angle joined rigidly (linear constraints: T is not a column selection), one clamped."""
    mat, sec = af.Material(E=1e7, nu=0.3, rho=1000.0), af.Rectangle(0.02, 0.01)
    a = af.Beam.straight((0, 0, 0), (1, 0, 0), 3, sec, mat, name="a")
    b = af.Beam.straight((1, 0, 0), (1, 0.8, 0), 3, sec, mat, name="b")
    model = af.Model([a, b])
    model.clamp(a, "start")
    model.connect(a, "end", b, "start")
    return model


@functools.lru_cache(maxsize=None)
def coordinates(model_name: str, backend: str) -> CholeskyCoordinates:
    return CholeskyCoordinates({"pendulum": pendulum, "frame": frame}[model_name](), backend)


@pytest.mark.parametrize("model_name", ["pendulum", "frame"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_mass_matrix_is_the_identity_in_cholesky_coordinates(model_name, backend):
    c = coordinates(model_name, backend)
    assert c.backend == backend
    assert np.abs(c.mass_in_p() - np.eye(c.nz)).max() <= 1e-12
    L = c.L.toarray()
    assert np.abs(np.triu(L, 1)).max() == 0.0                           # lower triangular
    Mp = c.Mc.toarray()[np.ix_(c.perm, c.perm)]
    assert np.abs(L @ L.T - Mp).max() <= 1e-14 * np.abs(Mp).max()
    assert c.nnz_L == np.count_nonzero(L)


@pytest.mark.parametrize("model_name", ["pendulum", "frame"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_to_p_and_to_z_are_inverse(model_name, backend):
    c = coordinates(model_name, backend)
    rng = np.random.default_rng(3)
    z = rng.standard_normal((4, c.nz))
    assert np.abs(c.to_z(c.to_p(z)) - z).max() <= 1e-12 * np.abs(z).max()
    assert np.abs(c.to_p(c.to_z(z)) - z).max() <= 1e-12 * np.abs(z).max()
    assert np.allclose(c.to_p(z[1]), c.to_p(z)[1], rtol=0, atol=1e-15)
    q = c.q_of_p(c.to_p(z[0]))
    assert np.abs(c.p_of_q(q) - c.to_p(z[0])).max() <= 1e-12 * np.abs(c.to_p(z[0])).max()


@pytest.mark.parametrize("backend", BACKENDS)
def test_kinetic_energy_and_virtual_work_are_invariant(backend):
    c = coordinates("frame", backend)
    rng = np.random.default_rng(4)
    zd, f, dz = rng.standard_normal((3, c.nz))
    assert np.isclose(c.kinetic(c.to_p(zd)), 0.5 * zd @ (c.Mc @ zd), rtol=1e-13, atol=0)
    assert np.isclose(c.force_to_p(f) @ c.to_p(dz), f @ dz, rtol=1e-11, atol=1e-12 * np.abs(f).sum())


def test_auto_backend_is_cholmod_where_scikit_sparse_installs():
    c = CholeskyCoordinates(pendulum())
    assert c.backend == ("cholmod" if cholmod_available() else "superlu")


@functools.lru_cache(maxsize=None)
def explicit_runs(backend: str):
    model = pendulum()
    dt, t_end = 4e-4, 0.05                                              # 125 steps below the critical 4.6e-4 s
    lib = af.solve_dynamic(model, t_end=t_end, dt=dt, integrator="explicit")
    run = solve_explicit_p(model, t_end, dt, chol=coordinates("pendulum", backend), check_stability=False)
    return lib, run


@pytest.mark.parametrize("backend", BACKENDS)
def test_explicit_run_in_p_matches_the_library_explicit_scheme(backend):
    lib, run = explicit_runs(backend)
    assert run.steps == lib.steps == 125
    assert np.abs(run.time - lib.time).max() <= 1e-15
    q_lib, v_lib = np.asarray(lib.states), np.asarray(lib.velocities)
    motion = np.abs(q_lib - q_lib[0]).max()                            # the largest coordinate change of the run
    assert motion > 0.1
    assert np.abs(run.states - q_lib).max() <= 1e-8 * motion
    assert np.abs(run.velocities - v_lib).max() <= 1e-8 * np.abs(v_lib).max()
    # the kinetic energy is (1/2) p_dot . p_dot
    K = 0.5 * np.einsum("ti,ti->t", run.p_dot, run.p_dot)
    assert np.allclose(K, lib.energy["kinetic"], rtol=1e-8, atol=1e-12 * lib.energy["kinetic"].max())


def test_explicit_run_refuses_a_step_above_the_critical_step():
    with pytest.raises(ValueError, match="critical step"):
        solve_explicit_p(pendulum(), 0.01, 1e-3)


def test_without_scikit_sparse_auto_falls_back_to_superlu(monkeypatch):
    import ancf_fem.solvers.cholesky as ch
    monkeypatch.setattr(ch, "cholmod_available", lambda: False)
    assert ch.CholeskyCoordinates(pendulum()).backend == "superlu"
    with pytest.raises(ValueError, match="scikit-sparse"):
        ch.CholeskyCoordinates(pendulum(), "cholmod")


def test_explicit_run_from_a_rigid_swing_matches_the_library():
    model = pendulum()
    _, v0 = af.rigid_state(model, angular_velocity=(0, 0, -2.0), about=(0, 0, 0))
    lib = af.solve_dynamic(model, t_end=0.01, dt=4e-4, integrator="explicit", v0=v0)
    run = solve_explicit_p(model, 0.01, 4e-4, v0=v0, chol=coordinates("pendulum", "superlu"), check_stability=False)
    q_lib = np.asarray(lib.states)
    assert np.abs(run.states - q_lib).max() <= 1e-8 * np.abs(q_lib - q_lib[0]).max()
    with pytest.raises(ValueError, match="v0 violates"):
        solve_explicit_p(model, 0.01, 4e-4, v0=np.ones(model.n), check_stability=False)


def test_cholesky_coordinates_of_the_quintic_element_give_the_identity_and_the_explicit_trajectory():
    model = soft_pendulum(3, order=5)
    I = CholeskyCoordinates(model).mass_in_p()
    I = I.toarray() if hasattr(I, "toarray") else np.asarray(I)
    assert np.abs(I - np.eye(I.shape[0])).max() < 1e-12
    dt = 0.5 * af.critical_time_step(model)
    run = solve_explicit_p(model, t_end=100 * dt, dt=dt)
    sim = af.solve_dynamic(model, t_end=100 * dt, dt=dt, integrator="explicit")
    change = np.abs(sim.states[-1] - model.reference_state()).max()
    assert np.abs(run.states[-1] - sim.states[-1]).max() < 1e-8 * change      # measured 1.4e-12 (200 steps)
