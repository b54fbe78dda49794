"""Config, frequency_response and state_space against the CLI's files and an independent solve."""

import json

import numpy as np
import pytest

import shakearray as sa


def cli_error(cli, tmp_path, *args):
    p = cli(*args, "--no-plots", "--out", str(tmp_path / "out"), expect=1)
    line = p.stderr.strip()
    assert line.startswith("shakearray: error: "), line
    assert not (tmp_path / "out").exists()
    return line[len("shakearray: error: "):]


def test_default_from_toml_and_set_give_one_configuration(tmp_path):
    path = tmp_path / "heavy.toml"
    path.write_text("[specimen]\nmass_kg = 8000\n")
    from_file = sa.Config.from_toml(path).to_dict()
    by_set = sa.Config.default().set("specimen.mass_kg", 8000).to_dict()
    by_text = sa.Config.default().set("specimen.mass_kg=8000").to_dict()
    assert from_file["specimen"]["mass_kg"] == 8000
    for d in (from_file, by_set, by_text):
        d.pop("set_by_user")
    assert from_file == by_set == by_text
    assert sa.Config.default().to_dict()["specimen"]["mass_kg"] == 12000


def test_set_takes_numbers_words_flags_and_lists_and_chains():
    c = sa.Config.default()
    assert c.set("simulate.sensor_noise", True).set("compensator.name", "ffc") is c
    c.set("compensator.force_error", 0.15).set("sensors.measured", ["displacement", "velocity", "acceleration", "delta_p"])
    d = c.to_dict()
    assert d["simulate"]["sensor_noise"] is True
    assert d["compensator"]["name"] == "ffc"
    assert d["compensator"]["force_error"] == 0.15
    # numpy's scalars are numbers
    c.set("specimen.mass_kg", np.float64(9000.5)).set("array.tables", np.int64(3))
    assert c.to_dict()["specimen"]["mass_kg"] == 9000.5 and c.to_dict()["array"]["tables"] == 3
    c.set("array.tables", 2)
    # a copy is independent
    e = c.copy().set("compensator.force_error", 0.05)
    assert c.to_dict()["compensator"]["force_error"] == 0.15
    assert e.to_dict()["compensator"]["force_error"] == 0.05


@pytest.mark.parametrize(
    "key,value",
    [
        ("specimen.mass_kg", -1),            # out of range
        ("specimen.mas_kg", 1),              # unknown key, with a suggestion
        ("specimen.mass_kg", "heavy"),       # wrong type
        ("array.tables", 0),                 # N < 1
        ("tvc.kd_fb_per_m", -5.0),           # an unstable loop
        ("compensator.name", "ffc_adaptive"),  # adaptive: no fixed realization
    ],
)
def test_bad_input_raises_value_error_with_the_cli_message(cli, tmp_path, key, value):
    text = json.dumps(value) if isinstance(value, str) else str(value)
    expected = cli_error(cli, tmp_path, "freq", "--set", f"{key}={text}")
    with pytest.raises(ValueError) as e:
        sa.frequency_response(sa.Config.default().set(key, value))
    assert str(e.value) == expected


def test_a_missing_or_malformed_file_raises_the_cli_message(cli, tmp_path):
    missing = tmp_path / "missing.toml"
    expected = cli_error(cli, tmp_path, "freq", "--config", str(missing))
    with pytest.raises(ValueError) as e:
        sa.Config.from_toml(missing)
    assert str(e.value) == expected
    bad = tmp_path / "bad.toml"
    bad.write_text("[specimen]\nmass_kg = = 3\n")
    expected = cli_error(cli, tmp_path, "freq", "--config", str(bad))
    with pytest.raises(ValueError) as e:
        sa.Config.from_toml(bad)
    assert str(e.value) == expected


def read_cli_frf(path):
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    header = path.read_text().splitlines()[0].split(",")
    return header, data


@pytest.mark.parametrize("sets", [[], ["compensator.name=ffc", "compensator.force_error=0.15"], ["array.tables=3"]])
def test_frequency_response_equals_the_cli_csv(cli_and_config, tmp_path, sets):
    cfg = cli_and_config("freq", tmp_path / "freq", sets)
    header, data = read_cli_frf(tmp_path / "freq" / "frequency_response.csv")
    f, H = sa.frequency_response(cfg)
    n = H.shape[0]
    assert H.shape == (n, n, len(f)) and H.dtype == np.complex128
    assert len(header) == 1 + 2 * n * n
    np.testing.assert_allclose(f, data[:, 0], rtol=1e-12, atol=0)
    worst = 0.0
    for i in range(n):
        for j in range(n):
            col = header.index(f"H{i + 1}{j + 1}_re")
            csv = data[:, col] + 1j * data[:, col + 1]
            worst = max(worst, np.max(np.abs(H[i, j] - csv) / np.abs(csv)))
    assert worst <= 1e-12


def test_frequency_response_at_given_frequencies_and_refused_ones():
    cfg = sa.Config.default()
    f, H = sa.frequency_response(cfg, [9.0, 1.0])
    assert list(f) == [9.0, 1.0] and H.shape == (2, 2, 2)
    for bad in ([0.0], [-1.0], [np.nan], [[1.0, 2.0]]):
        with pytest.raises(ValueError):
            sa.frequency_response(cfg, bad)


def test_state_space_equals_the_cli_export_and_gives_the_frequency_response(cli, tmp_path):
    cfg = sa.Config.default().set("compensator.name", "ffc")
    export = tmp_path / "ss.json"
    cli("freq", "--no-plots", "--out", str(tmp_path / "freq"), "--set", "compensator.name=ffc",
        "--export-state-space", str(export))
    j = json.loads(export.read_text())
    A, B, C, D, names = sa.state_space(cfg)
    for m, key in ((A, "A"), (B, "B"), (C, "C"), (D, "D")):
        np.testing.assert_array_equal(m, np.array(j[key], dtype=float).reshape(m.shape))
    assert names["states"] == [s["name"] for s in j["states"]]
    assert names["inputs"] == [s["name"] for s in j["inputs"]]
    assert names["outputs"] == [s["name"] for s in j["outputs"]]
    assert names["output_units"] == [s["unit"] for s in j["outputs"]]
    # An independent answer: C (sI - A)^-1 B + D at the acceleration outputs.
    rows = [names["outputs"].index(f"table{i}.acceleration") for i in (1, 2)]
    f = np.array([0.5, 5.0, 9.0, 30.0, 100.0])
    _, H = sa.frequency_response(cfg, f)
    for k, fk in enumerate(f):
        s = 2j * np.pi * fk
        G = C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D
        assert np.max(np.abs(G[rows, :] - H[:, :, k])) <= 1e-9 * np.max(np.abs(H[:, :, k]))


def test_a_state_space_from_numpy_is_the_table_and_validate_needs_records():
    # x'' = -w^2 x - 2 zeta w x' + w^2 u, one table, bare: H = w^2 / (s^2 + 2 zeta w s + w^2).
    w, z = 2 * np.pi * 20.0, 0.6
    A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    B = np.array([[0.0], [w * w]])
    C = np.array([[1.0, 0.0]])
    cfg = sa.Config.default().set("array.tables", 1).set("specimen.model", "none").set_state_space(A, B, C)
    f, H = sa.frequency_response(cfg, [1.0, 20.0, 90.0])
    s = 2j * np.pi * np.asarray(f)
    assert np.allclose(H[0, 0, :], w * w / (s * s + 2 * z * w * s + w * w), rtol=1e-9, atol=0)
    assert cfg.to_dict()["table_model"]["model"] == "state_space"
    with pytest.raises(ValueError, match="the sizes disagree"):
        sa.Config.default().set("array.tables", 1).set_state_space(A, np.zeros((3, 1)), C)
    with pytest.raises(ValueError, match="validate.records lists no record"):
        sa.validate(sa.Config.default())


def test_the_marths_plant_is_a_coupled_pair_of_tables_from_its_published_zpk():
    import os
    path = os.path.join(os.environ["SHAKEARRAY_SOURCE_DIR"], "configs", "marths_plant.toml")
    cfg = sa.Config.from_toml(path)
    f = np.array([0.5, 5.0, 40.0])
    _, H = sa.frequency_response(cfg, f)
    tp = 2 * np.pi
    frame = [-50 - 63j, -50 + 63j]  # Hz, as the benchmark's code writes its roots

    def zpk(s, k, zeros_hz, poles_hz):
        return k * np.prod([s - tp * r for r in zeros_hz]) / np.prod([s - tp * r for r in poles_hz + frame])

    for k, fk in enumerate(f):
        s = 1j * tp * fk
        want = np.array([[zpk(s, 2165.2, [-120, -90], [-2.65, -40]), zpk(s, 4.5394e6, [-3], [-3.5, -18.5])],
                         [zpk(s, 349.95, [-120, -90], [-2.65, -40]), zpk(s, 1.9238e7, [-5], [-3.5, -18.5])]])
        assert np.allclose(H[:, :, k], want, rtol=1e-9, atol=0)
    assert cfg.to_dict()["table_model"]["model"] == "transfer_matrix"
