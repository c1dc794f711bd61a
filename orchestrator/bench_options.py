"""Command-line options of ``acsr bench case`` (shared by ``acsr bench`` and the bench module).

Kept free of heavy imports: the CLI builds its parser from it without loading numpy or fmpy.
"""

from __future__ import annotations

from typing import Any


def add_case_bench_arguments(parser: Any) -> None:
    """Add the ``acsr bench case`` options to an argparse parser or argument group."""
    parser.add_argument("--system", default="dist/acsr_bo105.ssp",
                        help="helicopter system (default dist/acsr_bo105.ssp)")
    parser.add_argument("--mu", type=float, default=0.3, help="advance ratio (default 0.3)")
    parser.add_argument("--controller", default="imp", help="controller (default imp)")
    parser.add_argument("--revs", type=int, default=2,
                        help="timed revolutions per phase (default 2)")
    parser.add_argument("--algorithm", default=None,
                        choices=["jacobi", "gauss-seidel", "iterative"],
                        help="master algorithm (default: the case's, as `acsr run`)")
    parser.add_argument("--libcosim-steps", type=int, default=120,
                        help="libcosim steps, the first 20 untimed (default 120)")
    parser.add_argument("--no-libcosim", action="store_true", help="skip libcosim")
    parser.add_argument("--json", default=None, help="also write the figures to this file")
