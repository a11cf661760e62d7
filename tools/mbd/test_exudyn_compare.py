#!/usr/bin/env python3
"""Independent reference: the tip history of 10-link chains (revolute and bushing) from
tankdyn-mbd against Exudyn (pip install exudyn).

Runs under `cargo test` through crates/tankdyn-mbd/tests/exudyn_reference.rs. Without exudyn
it FAILS when CI=true or TANKDYN_REQUIRE_REFERENCES=1 (as crates' SciPy comparisons do) and
skips, saying so, otherwise.

Run alone: python3 tools/mbd/test_exudyn_compare.py
"""
import importlib.util
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
HAVE_EXUDYN = importlib.util.find_spec("exudyn") is not None and importlib.util.find_spec("numpy") is not None


def references_required():
    on = lambda k: os.environ.get(k, "").strip().lower() in ("1", "true", "yes")
    return on("CI") or on("TANKDYN_REQUIRE_REFERENCES")


if not HAVE_EXUDYN and references_required():
    sys.exit("reference missing: exudyn/numpy not importable by this python "
             "(python3 -m pip install numpy exudyn); CI=true or TANKDYN_REQUIRE_REFERENCES=1 "
             "makes that a failure")


@unittest.skipUnless(HAVE_EXUDYN, "exudyn not installed (pip install numpy exudyn)")
class ChainAgainstExudyn(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        import bench_exudyn
        cls.b = bench_exudyn
        cls.exe = bench_exudyn.rust_binary()

    def compare(self, kind, tol):
        _, _, trows = self.b.run_rust(self.exe, kind, 10, 1.0, 1e-3, 1)
        _, erows = self.b.run_exudyn(kind, 10, 1.0, 1e-3, 1)
        diff = self.b.max_tip_diff(trows, erows)
        print(f"{kind}: max tip difference {diff:.2e} m")
        self.assertLess(diff, tol)

    def test_revolute_chain_matches_exudyn(self):
        self.compare("revolute", 1e-3)

    def test_bushing_chain_matches_exudyn(self):
        self.compare("bushing", 1e-3)


if __name__ == "__main__":
    unittest.main()
