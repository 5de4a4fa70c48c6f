"""``benchmarks.quality_variants``: parameter sets at ours' nominal point measure what
``make quality`` measures there (the same row per drive), a set equal to the defaults
differs from them in nothing, and a bad set is refused before anything is simulated."""

from __future__ import annotations

import json
from dataclasses import asdict

import pytest

from benchmarks import quality, quality_variants
from liftoff_sim.population import run_population, sample_population


@pytest.mark.parametrize(
    ("variant", "expected"),
    [
        ("no-colon", "expected LABEL:NAME=VALUE"),
        ("empty:", "expected LABEL:NAME=VALUE"),
        ("x:warning_roll_ratio=7", "warning_roll_ratio"),
        ("x:no_such_parameter=1", "no_such_parameter"),
        ("defaults:ttl_rise_s=1", "the defaults' row"),
    ],
)
def test_a_bad_variant_exits_2_before_simulating(tmp_path, capsys, variant, expected):
    cache = tmp_path / "cache"
    assert quality_variants.main(["--cache", str(cache), "--variant", variant]) == 2
    err = capsys.readouterr().err
    assert err.startswith("quality_variants: ") and expected in err
    assert not cache.exists()


def test_repeated_labels_exit_2(tmp_path, capsys):
    argv = [
        "--cache",
        str(tmp_path / "c"),
        "--variant",
        "a:ttl_rise_s=1",
        "--variant",
        "a:ttl_rise_s=2",
    ]
    assert quality_variants.main(argv) == 2
    assert "repeated: a" in capsys.readouterr().err


@pytest.fixture(scope="module")
def two_drives(tmp_path_factory):
    """The development set's first two drives, simulated on the plant into a fresh cache."""
    cache = tmp_path_factory.mktemp("variants-cache")
    return str(cache), run_population(sample_population("dev", 2), str(cache), 1, None)


def test_the_nominal_rows_are_make_qualitys(two_drives):
    """Per drive, the defaults' row is ``make quality``'s row of ours at its nominal
    threshold, key for key; a set whose value is the default's is the same row again."""
    _cache, recs = two_drives
    same = quality_variants.parse_variant("same:ttl_rise_s=1.2")
    for r in recs:
        ours = quality_variants.evaluate_variants((asdict(r), [("defaults", {}), same], "thesis"))
        full = quality.evaluate_drive((asdict(r), None, (quality.OURS,), "thesis"))
        i = quality.SWEEPS[quality.OURS].index(quality.NOMINAL[quality.OURS])
        nominal = full["results"][quality.OURS][i]
        assert ours["results"]["defaults"] == nominal
        assert ours["results"]["same"] == nominal


def test_the_cli_reports_every_set_against_the_defaults(two_drives, tmp_path, capsys):
    cache, recs = two_drives
    out = tmp_path / "variants.json"
    argv = ["-n", "2", "--cache", cache, "--processes", "1", "--json", str(out)]
    argv += ["--variant", "nottl:advisory_ttl_s=0.3,warning_ttl_s=0.2,critical_ttl_s=0.1"]
    assert quality_variants.main(argv) == 0
    text = capsys.readouterr().out
    assert "defaults" in text and "nottl against defaults:" in text
    got = json.loads(out.read_text())
    assert set(got["sets"]) == {"defaults", "nottl"}
    assert got["sets"]["nottl"] == {
        "advisory_ttl_s": 0.3,
        "warning_ttl_s": 0.2,
        "critical_ttl_s": 0.1,
    }
    m = got["nottl"]["metrics"]
    assert m["threshold"] == quality.NOMINAL[quality.OURS]
    benign = [r.spec.name for r in recs if r.label == "benign"]
    assert set(m["false_warnings"]) <= set(benign)
    diff = got["nottl"]["against_defaults"]
    base = got["defaults"]["metrics"]
    assert set(diff["benign_spared"]) == set(base["false_warnings"]) - set(m["false_warnings"])
