"""What each layer loads: reading a campaign file needs no OpenCL (issue 27)."""

import subprocess
import sys


def _loads_pyopencl(code: str) -> bool:
    """Whether running ``code`` in a fresh interpreter leaves pyopencl in sys.modules."""
    out = subprocess.run([sys.executable, "-c", f"import sys\n{code}\n"
                          "print('pyopencl' in sys.modules)"],
                         capture_output=True, text=True, check=True).stdout
    return out.strip().splitlines()[-1] == "True"


def test_parsing_a_campaign_loads_no_opencl():
    assert not _loads_pyopencl("import clrough.campaign as c\nc.load_campaign('paper-small')")


def test_the_scan_method_names_are_its_strategies():
    """``clrough.scan.METHODS`` (from clrough.scan_names, for the campaign) names the
    strategies, in their order."""
    from clrough import scan, scan_names
    assert scan.METHODS is scan_names.METHODS == tuple(scan.STRATEGIES)
    assert scan.SLIDER_DOFS is scan_names.SLIDER_DOFS
    from clrough.scan.tilt import CENTRE
    assert scan_names.CENTRE == CENTRE  # the campaign's default load point, the scan's
