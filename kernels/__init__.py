"""Warp kernels of warpsph: the physics only (no orchestration, no I/O).

The SPH smoothing function W is called a *smoothing function* here, because "kernel" already
means a Warp kernel. Equation numbers refer to Veen & Gourlay, "An investigation of slam events
in two dimensions using SPH" (the paper in shared/seed), as corrected in DESIGN.md.

    smoothing.py  W and dW/dr: truncated Gaussian (eq. 4), Wendland C2
    eos.py        Tait equation of state (eq. 9-10) and its inverse; the phases' table (water, air)
    rates.py      continuity (eq. 8) + momentum with artificial viscosity (eq. 11-13); with air
                  the volume form and the contact state between the phases
    ghosts.py     ghost (mirror) particles for free-slip walls (paper section 2.6)
    mls.py        MLS density re-initialisation (eq. 14), Shepard fallback
    diffusion.py  renormalised density gradients for delta-SPH's renormalised form (optional)
    shifting.py   particle shifting down the concentration gradient (optional, not in the paper)
    integrate.py  time-integration updates (predictor-corrector, Verlet)
    probes.py     pressure probes, wave gauges, surge front
    reduce.py     adaptive time step and health checks
"""
