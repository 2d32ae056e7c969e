"""The machine a generated number was measured on, as the pages name it."""
import pathlib
import subprocess


def cpu_model() -> str:
    """The CPU's model name: /proc/cpuinfo's `model name`, else lscpu's `Model name`, else
    "unknown CPU" (the benchmark tables, the wall times, the tuning map and the
    communication-step table all name it the same way)."""
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    return "unknown CPU"
