"""The controller on a target: :mod:`msvctl.target.pil`, processor in the loop (QEMU)."""
