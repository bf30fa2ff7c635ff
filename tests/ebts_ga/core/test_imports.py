"""The EBTS core is ROS-free and physics-free."""
import subprocess
import sys


def test_core_imports_neither_rclpy_nor_pybullet():
    code = ('import sys, ebts_ga.core, ebts_ga.core.rules, ebts_ga.core.table_io; '
            'bad = [m for m in ("rclpy", "pybullet", "ebts_msgs") if m in sys.modules]; '
            'print(bad); sys.exit(1 if bad else 0)')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
