"""The fuselage benchmark's adapter-step timing (held and ramped hub loads) runs and reports
positive CPU times for both modes (the figures themselves come from the command)."""

from __future__ import annotations

import pytest

from fmus.fuselage import benchmark


def test_fuselage_benchmark_times_the_held_and_ramped_adapter_step() -> None:
    result = benchmark.measure_adapter_step(repeats=10)
    assert set(result) == {"adapter_held_us", "adapter_ramp_us"}
    assert all(0.0 < v < 1e5 for v in result.values()), result


def test_fuselage_benchmark_reads_its_command_line(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        benchmark.main(["--help"])
    assert "--fmu" in capsys.readouterr().out
