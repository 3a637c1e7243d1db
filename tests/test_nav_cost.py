"""msv_nav_step's cost on the flight target: bench/nav_cost under QEMU (-icount shift=0).

The limits are the issue's aims less the controller's share (docs/navigation.md, "Cost"):
the median step well within 6,000 - 2,700, and the step with a fix replayed 20 samples
within 15,000 - 10,040 (the controller's worst found, firmware/budgets.toml). The measured
figures are in docs/navigation.md; a change that costs more must update both.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from toolcheck import require_tool

ROOT = Path(__file__).resolve().parents[1]

MEDIAN_LIMIT = 1_400  # measured 1,160
LAG20_LIMIT = 4_900  # measured 4,720 (15,000 - 10,040 = 4,960)
LAG31_LIMIT = 6_000  # measured 5,800


def test_nav_step_instructions_on_the_m4f(tmp_path: Path) -> None:
    require_tool("arm-none-eabi-gcc")
    cmake = require_tool("cmake")
    qemu = require_tool("qemu-system-arm")
    build = tmp_path / "navcost"
    subprocess.run(
        [cmake, "-S", str(ROOT / "bench" / "nav_cost"), "-B", str(build),
         f"-DCMAKE_TOOLCHAIN_FILE={ROOT / 'cmake' / 'arm-none-eabi.cmake'}",
         "-DMSVCTL_USE_FLOAT=ON"],
        check=True, capture_output=True,
    )  # fmt: skip
    subprocess.run([cmake, "--build", str(build)], check=True, capture_output=True)
    res = subprocess.run(
        [qemu, "-M", "mps2-an386", "-nodefaults", "-display", "none", "-icount", "shift=0",
         "-semihosting-config", "enable=on,target=native", "-kernel",
         str(build / "nav_cost.elf")],
        check=True, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    rows = {
        int(m.group(1)): (int(m.group(2)), int(m.group(4)), int(m.group(5)))
        for m in re.finditer(
            r"lag (\d+): median (\d+), worst (\d+), worst with a fix (\d+) instructions;"
            r" mode \d+ fused (\d+) rejected (\d+)",
            res.stdout + res.stderr,  # semihosting's console is QEMU's stderr here
        )
    }
    assert set(rows) == {0, 1, 10, 20, 31}, res.stdout + res.stderr
    for lag, (median, _worst_fix, fused) in rows.items():
        assert median <= MEDIAN_LIMIT, (lag, median)
        assert fused >= 99, (lag, fused)  # the bench's fixes are consistent: all fused
    assert rows[20][1] <= LAG20_LIMIT, rows[20]
    assert rows[31][1] <= LAG31_LIMIT, rows[31]
