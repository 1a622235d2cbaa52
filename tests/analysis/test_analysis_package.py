import subprocess
import sys

import porofilm.analysis as analysis


def test_every_public_name_resolves():
    for name in analysis.__all__:
        assert getattr(analysis, name) is not None


def test_the_report_imports_neither_the_simulator_nor_the_optimizer():
    code = ("import sys, porofilm.analysis.report, porofilm.analysis.findings, porofilm.analysis.describe; "
            "print(sorted(m for m in sys.modules if m.startswith(('porofilm.sim', 'porofilm.optimize'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
