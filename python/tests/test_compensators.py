"""The compensator registry from Python, and compensators written in Python."""

import numpy as np
import pytest

import shakearray as sa

QUICK = "simulate.time_scale=0.25"


class FfcTwin:
    """The paper's FFC in numpy: the C++ FFC's own discrete realization, stepped as the loop
    steps an LTI compensator (y = Cd z + Dd u, then z = Ad z + Bd u)."""

    def __init__(self, force_error=0.0):
        self.force_error = force_error

    def configure(self, context):
        cfg = sa.Config.default().set("compensator.name", "ffc")
        cfg.set("compensator.force_error", self.force_error)
        cpp = sa.create_compensator("ffc", cfg, force_error=self.force_error)
        self.Ad, self.Bd, self.Cd, self.Dd, self.inputs, self.outputs = cpp.discrete_realization()
        self.required_signals = cpp.required_signals
        self.n = context["n_tables"]
        assert context["sample_rate_hz"] == 4096.0 and context["model"]["tables"][0]["mass_kg"] > 0
        self.reset()

    def reset(self):
        self.z = np.zeros(self.Ad.shape[0])

    def step(self, signals):
        u = signals.values.ravel()[self.inputs]
        y = self.Cd @ self.z + self.Dd @ u
        self.z = self.Ad @ self.z + self.Bd @ u
        out = np.zeros(self.n)
        np.add.at(out, self.outputs, y)
        return out


def configured_twin(force_error=0.0):
    twin = FfcTwin(force_error)
    twin.configure({"n_tables": 2, "sample_rate_hz": 4096.0, "model": {"tables": [{"mass_kg": 1.0}]}})
    return twin


def assert_same_run(a, b):
    # The C++ filter's step is one SIMD product with fused multiply-adds
    # (core/dense_kernel.hpp), the twin's numpy's: they round apart, and the loop carries
    # that over the run (3.7e-11 of a column's peak measured; 1e-12 before the kernel).
    assert a.channels == b.channels and a.samples == b.samples
    scale = np.max(np.abs(a.data), axis=0) + 1e-300
    assert np.max(np.abs(a.data - b.data) / scale) <= 1e-10


def test_a_python_compensator_changes_a_run_as_its_cpp_twin_does():
    base = sa.Config.default().set(QUICK)
    for gamma in (0.0, 0.15):
        cpp = sa.simulate(base.copy().set("compensator.name", "ffc").set("compensator.force_error", gamma))
        twin = configured_twin(gamma)
        py = sa.simulate(base, compensator=twin)
        assert_same_run(cpp, py)
        tvc = sa.simulate(base)
        # and the change is real: FFC moves the table accelerations by a tenth of their size
        col = tvc.channels.index("table1.acceleration_m_s2")
        assert np.max(np.abs(py.data[:, col] - tvc.data[:, col])) > 0.1 * np.max(np.abs(tvc.data[:, col]))
        # the metrics of the two runs, equal to the rounding that separates them (above)
        a, b = py.metrics["tables"][0]["acceleration"], cpp.metrics["tables"][0]["acceleration"]
        assert a.keys() == b.keys() and all(a[k] == pytest.approx(b[k], rel=1e-9) for k in a)


@pytest.fixture(scope="module")
def ffc_twin():
    """FfcTwin in the registry as "ffc_twin" (once per process: a name is registered once)."""
    if "ffc_twin" not in [c["name"] for c in sa.compensators()]:
        assert sa.register_compensator(FfcTwin, name="ffc_twin", summary="FFC in numpy",
                                       params={"force_error": 0.0}) == "ffc_twin"
    return "ffc_twin"


def test_a_registered_python_class_is_chosen_by_a_config_line(ffc_twin):
    listed = {c["name"]: c for c in sa.compensators()}
    assert listed["ffc_twin"]["summary"] == "FFC in numpy"
    assert [p["name"] for p in listed["ffc_twin"]["params"]] == ["force_error"]
    assert "ffc_twin" in sa.describe_compensators()
    cfg = sa.Config.default().set(QUICK)
    by_name = sa.simulate(cfg.copy().set("compensator.name", "ffc_twin").set("compensator.force_error", 0.15))
    cpp = sa.simulate(cfg.copy().set("compensator.name", "ffc").set("compensator.force_error", 0.15))
    assert_same_run(cpp, by_name)
    with pytest.raises(ValueError, match="registered twice"):
        sa.register_compensator(FfcTwin, name="ffc_twin")
    with pytest.raises(ValueError, match="force_eror"):
        sa.simulate(cfg.copy().set("compensator.name", "ffc_twin").set("compensator.force_eror", 0.1))
    with pytest.raises(ValueError, match="force_error"):
        sa.simulate(cfg.copy().set("compensator.name", "ffc_twin").set("compensator.force_error", "high"))


def test_a_compensator_that_corrects_nothing_leaves_tvcs_run_to_the_last_digit():
    class Nothing:
        required_signals = ["measured_acceleration"]

        def step(self, signals):
            return [0.0] * signals.n_tables

    cfg = sa.Config.default().set(QUICK)
    np.testing.assert_array_equal(sa.simulate(cfg, compensator=Nothing()).data, sa.simulate(cfg).data)


def test_signals_hold_the_loop_signals_by_name():
    seen = []

    class Look:
        def step(self, s):
            if len(seen) < 3:
                seen.append((s.t_s, s.dt_s, s.values.copy(), s["reference_acceleration"].copy()))
            return np.zeros(s.n_tables)

    run = sa.simulate(sa.Config.default().set(QUICK), compensator=Look())
    assert [t for t, *_ in seen] == [0.0, 1 / 4096, 2 / 4096]
    t, dt, values, ref = seen[2]
    assert dt == 1 / 4096 and values.shape == (2, len(sa.SIGNALS))
    np.testing.assert_array_equal(ref, values[:, sa.SIGNALS.index("reference_acceleration")])
    np.testing.assert_array_equal(ref, run.data[2, [run.channels.index(f"table{i}.reference_acceleration_m_s2")
                                                    for i in (1, 2)]])


def test_an_exception_in_step_is_raised_by_simulate():
    class Boom:
        def step(self, s):
            if s.t_s > 0.5:
                raise ArithmeticError("boom")
            return np.zeros(s.n_tables)

    with pytest.raises(ArithmeticError, match="boom") as e:
        sa.simulate(sa.Config.default().set(QUICK), compensator=Boom())
    assert any("compensator 'Boom' step() at t = 0.50" in n for n in getattr(e.value, "__notes__", []))

    class WrongLength:
        def step(self, s):
            return [0.0, 0.0, 0.0]

    with pytest.raises(ValueError, match="3 corrections for 2 tables"):
        sa.simulate(sa.Config.default().set(QUICK), compensator=WrongLength())
    with pytest.raises(ValueError, match="step"):
        sa.simulate(sa.Config.default(), compensator=object())

    class Unmeasured:
        required_signals = ["measured_force"]

        def step(self, s):
            return np.zeros(s.n_tables)

    with pytest.raises(ValueError, match="does not measure force"):
        sa.simulate(sa.Config.default(), compensator=Unmeasured())


def test_created_compensators_step_and_realize():
    ffc = sa.create_compensator("ffc", force_error=0.15)
    assert ffc.name == "ffc" and ffc.params["force_error"] == 0.15
    A, B, C, D, names = ffc.realization()
    assert A.shape[0] == A.shape[1] == B.shape[0] and names["outputs"] == ["table1.drive_correction",
                                                                           "table2.drive_correction"]
    values = np.zeros((2, len(sa.SIGNALS)))
    values[:, sa.SIGNALS.index("measured_acceleration")] = 1.0
    ffc.reset()
    y = ffc.step(0.0, values)
    Ad, Bd, Cd, Dd, inputs, outputs = ffc.discrete_realization()
    np.testing.assert_allclose(y, Dd @ values.ravel()[inputs], rtol=1e-15)
    assert sa.create_compensator("ffc_adaptive").realization() is None
    with pytest.raises(ValueError, match="unknown compensator 'nope'"):
        sa.create_compensator("nope")
    with pytest.raises(ValueError, match="force_error"):
        sa.create_compensator("ffc", force_error=5.0)
    # simulate builds a fresh one of the same name and parameters
    cfg = sa.Config.default().set(QUICK)
    assert_same_run(sa.simulate(cfg, compensator=ffc),
                    sa.simulate(cfg.copy().set("compensator.name", "ffc").set("compensator.force_error", 0.15)))


def test_a_registered_python_compensator_runs_in_a_suites_worker_threads(ffc_twin, tmp_path):
    suite = tmp_path / "suite.toml"
    suite.write_text("""[suite]
name = "python"
set = ["simulate.time_scale=0.25"]
[axes]
compensators = [{ label = "ffc", name = "ffc" }, { label = "twin", name = "ffc_twin" }]
gamma_pct = [0, 15]
""")
    r = sa.bench(str(suite), tmp_path / "out", jobs=2)
    res = r["results"]
    assert list(res["compensator"]) == ["ffc", "ffc", "twin", "twin"]
    assert list(res["status"]) == ["ok"] * 4
    # the twin's rows are the C++ FFC's (the suite writes 6 significant digits)
    for col in ("j2_nrms_pct", "j3_peak_pct", "peak_drive"):
        np.testing.assert_array_equal(res[col][:2], res[col][2:])
    assert res["j2_nrms_pct"][0] != res["j2_nrms_pct"][1]  # gamma changes the run


class DeclaredTwin(FfcTwin):
    """FfcTwin that declares its realization: the C++ FFC's discrete one, by name."""

    def configure(self, context):
        super().configure(context)
        names = [f"table{i // len(sa.SIGNALS) + 1}.{sa.SIGNALS[i % len(sa.SIGNALS)]}" for i in self.inputs]
        self.realization = {"A": self.Ad, "B": self.Bd, "C": self.Cd, "D": self.Dd, "inputs": names,
                            "outputs": [f"table{t + 1}.drive_correction" for t in self.outputs], "discrete": True}


class WronglyDeclared(DeclaredTwin):
    """Declares a realization with twice the feedthrough its step() has."""

    def configure(self, context):
        super().configure(context)
        self.realization = dict(self.realization, D=2.0 * self.Dd)


def test_a_declared_realization_gives_the_frequency_view_and_conformance_checks_it():
    if "declared_twin" not in [c["name"] for c in sa.compensators()]:
        sa.register_compensator(DeclaredTwin, name="declared_twin", params={"force_error": 0.0})
    cfg = sa.Config.default()
    f = [1.0, 9.0, 30.0]
    _, H_py = sa.frequency_response(cfg.copy().set("compensator.name", "declared_twin"), f)
    _, H_cpp = sa.frequency_response(cfg.copy().set("compensator.name", "ffc"), f)
    # Its continuous form is the one whose Tustin discretization it is: the C++ FFC's own.
    assert np.max(np.abs(H_py - H_cpp)) <= 1e-8 * np.max(np.abs(H_cpp))
    good = sa.conformance(DeclaredTwin, n_tables=[2])
    assert good["passed"], good["text"]
    assert "views agree: ok" in good["text"] and "no allocation: skipped" in good["text"]
    bad = sa.conformance(WronglyDeclared, n_tables=[2])
    assert not bad["passed"]
    assert "views agree: FAILED" in bad["text"], bad["text"]


def test_python_parameters_carry_unit_limits_and_help():
    class Gain:
        params = {"g": {"default": 0.1, "unit": "1", "min": 0.0, "max": 1.0, "help": "the drive's gain"},
                  "mode": {"default": "fast", "choices": ["fast", "slow"], "help": "how"}}

        def __init__(self, g=0.1, mode="fast"):
            self.g = g

        def step(self, s):
            return self.g * s["tvc_drive"]

    if "py_gain_limits" not in [c["name"] for c in sa.compensators()]:
        sa.register_compensator(Gain, name="py_gain_limits")
    listed = {c["name"]: c for c in sa.compensators()}["py_gain_limits"]
    g = {p["name"]: p for p in listed["params"]}["g"]
    assert g["unit"] == "1" and g["help"] == "the drive's gain"
    assert "py_gain_limits" in sa.describe_compensators() and "the drive's gain" in sa.describe_compensators()
    cfg = sa.Config.default().set(QUICK).set("compensator.name", "py_gain_limits")
    with pytest.raises(ValueError, match=r"compensator.g = 2 must be in \[0, 1\]"):
        sa.simulate(cfg.copy().set("compensator.g", 2.0))
    with pytest.raises(ValueError, match="must be \"fast\" or \"slow\""):
        sa.simulate(cfg.copy().set("compensator.mode", "medium"))
    with pytest.raises(ValueError, match="unknown field 'maximum'"):
        sa.register_compensator(Gain, name="py_gain_bad", params={"g": {"default": 0.1, "maximum": 1.0}})


EPS = 0.07


class ScaleCommand:
    """Shapes the command: each table's reference a, v, d scaled by 1 + EPS."""

    ports = "command"
    required_signals = ["reference_acceleration", "reference_velocity", "reference_displacement"]

    def step(self, signals):
        return EPS * signals.values[:, :3]


class ScaleCommandBoth(ScaleCommand):
    """The same on both ports, with a zero drive correction, and its realization declared."""

    ports = ("drive", "command")

    def configure(self, context):
        n = context["n_tables"]
        names = ["reference_acceleration", "reference_velocity", "reference_displacement"]
        commands = ["command_acceleration", "command_velocity", "command_displacement"]
        self.realization = {
            "A": np.zeros((0, 0)), "B": np.zeros((0, 3 * n)), "C": np.zeros((3 * n, 0)),
            "D": EPS * np.eye(3 * n),
            "inputs": [f"table{i + 1}.{s}" for i in range(n) for s in names],
            "outputs": [f"table{i + 1}.{c}" for i in range(n) for c in commands],
            "discrete": False,
        }

    def step(self, signals):
        return np.zeros(signals.n_tables), EPS * signals.values[:, :3]


def test_a_python_compensator_on_the_command_port_is_the_reference_scaled_by_hand():
    base = sa.Config.default().set(QUICK)
    by_hand = sa.simulate(base.copy().set("simulate.amplitude_scale", 0.1 * (1.0 + EPS)))
    for comp in (ScaleCommand(), ScaleCommandBoth()):
        shaped = sa.simulate(base, compensator=comp)
        for ch in ("table1.acceleration_m_s2", "table2.acceleration_m_s2", "table1.drive"):
            a, b = shaped[ch], by_hand[ch]
            assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), ch
    # The declared realization is the frequency view's, and the conformance suite checks it
    # against step() (the command port's too).
    if "py_scale_command" not in [c["name"] for c in sa.compensators()]:
        sa.register_compensator(ScaleCommandBoth, name="py_scale_command")
    f = [2.0, 9.0]
    _, H = sa.frequency_response(base.copy().set("compensator.name", "py_scale_command"), f)
    _, H0 = sa.frequency_response(base, f)
    assert np.max(np.abs(H - (1.0 + EPS) * H0)) <= 1e-9 * np.max(np.abs(H0))
    rep = sa.conformance(ScaleCommandBoth, n_tables=[2])
    assert rep["passed"], rep["text"]
    assert "ports: ok" in rep["text"], rep["text"]


def test_a_python_compensator_off_its_ports_is_refused_naming_them():
    class DriveOnlyButCommands(ScaleCommandBoth):
        ports = "drive"

    class Unknown(ScaleCommand):
        ports = ("drive", "valve")

    class WrongShape(ScaleCommand):
        def step(self, signals):
            return np.zeros(signals.n_tables)

    base = sa.Config.default().set(QUICK)
    with pytest.raises(ValueError, match=r"realization output 'table1.command_acceleration' is not on its ports"):
        sa.simulate(base, compensator=DriveOnlyButCommands())
    with pytest.raises(ValueError, match=r"ports names 'valve'; the ports are \"drive\" and \"command\""):
        sa.simulate(base, compensator=Unknown())
    with pytest.raises(ValueError, match=r"step\(\) returned 2 command values for 2 tables \(3 a table: a, v, d\)"):
        sa.simulate(base, compensator=WrongShape())


def test_a_python_compensator_returning_complex_numbers_is_refused():
    """numpy would cast them to their real parts without a word."""

    class Complex:
        def step(self, signals):
            return np.full(signals.n_tables, 0.01 + 0.02j)

    with pytest.raises(TypeError, match="step\\(\\) returned complex numbers; a correction is real"):
        sa.simulate(sa.Config.default().set(QUICK), compensator=Complex())
