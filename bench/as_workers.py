"""Bench scripts that evaluate in their own process run as workers do: started with glibc's baseline libm."""

from __future__ import annotations


def run_as_workers() -> None:
    """Restart this process with glibc's baseline libm (ebts_sim.portable_libm) unless it started with it."""
    try:
        from ebts_sim.portable_libm import restart_with_portable_libm
    except ImportError:  # a build from before portable_libm (bench/alternate.py's baseline): as its workers ran
        return
    restart_with_portable_libm()
