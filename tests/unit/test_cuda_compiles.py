"""Every kernel a run launches also compiles for CUDA (sm_90, the H100's), through Warp's NVRTC,
which needs no GPU: the kernels stay device-agnostic although no GPU checks them here. It catches
what only the CUDA build rejects (a host-only call, a construct NVRTC refuses); it cannot catch
what would go wrong at run time on a GPU."""
import tempfile

import pytest
import warp as wp

from warpsph.config import load_scene_file
from warpsph.scenes import scene_path
from warpsph.simulation import Simulation

ARCH = 90
_compiled: set = set()  # module names (their code's hash) compiled by an earlier case of this run


def _nvrtc_archs() -> set:
    wp.init()
    runtime = getattr(getattr(getattr(wp, "_src", None), "context", None), "runtime", None)
    return set(getattr(runtime, "nvrtc_supported_archs", None) or ())


# between them every kernel of the package: bodies and their ghosts, shifting and the fused rates
# pass, probes and the body monitor (wedge15); laminar viscosity over a no-slip floor and the front
# probe (dambreak_square); boundary particles and a second body (catamaran); the paper's
# predictor-corrector, pressure probes and wave gauges (dambreak); Verlet (tank); air (catamaran_air);
# body_contact "touch" (wedge15_cv); delta-SPH's renormalised gradients (wedge25)
CASES = {
    "wedge15": ["numerics.resolution=30", "numerics.shifting=6"],
    "dambreak_square": ["numerics.resolution=10/a"],
    "catamaran": ["numerics.resolution=30"],
    "dambreak": ["numerics.resolution=8", "numerics.profile=paper"],
    "tank": ["numerics.resolution=10", "numerics.integrator=verlet"],
    # air: the multiphase rates and MLS passes, beside boundary particles (its MLS every 5 x 3 steps)
    "catamaran_air": ["numerics.resolution=30", "numerics.reinit_every=5"],
    # ghosts only where the water touches the body: its coverage and contact kernels
    "wedge15_cv": ["numerics.resolution=30", "numerics.body_contact=touch"],
    "wedge25": ["numerics.resolution=30", "numerics.delta=0.1", "numerics.delta_form=renormalised"],
}


@pytest.mark.skipif(ARCH not in _nvrtc_archs(), reason="this Warp build has no NVRTC for sm_90")
@pytest.mark.parametrize("name", list(CASES))
def test_every_kernel_a_run_launches_compiles_for_cuda(name, monkeypatch):
    launched = {}
    launch = wp.launch

    def recording(kernel, *args, **kwargs):
        launched[kernel.module.name] = kernel.module
        return launch(kernel, *args, **kwargs)

    monkeypatch.setattr(wp, "launch", recording)
    sim = Simulation(load_scene_file(scene_path(name), CASES[name] + ["run.frame_rate=0"]))
    for _ in range(25):  # past the first MLS re-initialisation (every 20 steps)
        sim.advance()
    sim.sample_probes()
    assert len(launched) >= 8
    with tempfile.TemporaryDirectory() as folder:
        for name, module in launched.items():
            if name in _compiled:
                continue  # the same code, compiled for another case
            artifacts = wp.compile_aot_module(module, arch=ARCH, module_dir=folder)
            assert artifacts and all(str(a).endswith((".cubin", ".ptx")) for a in artifacts), name
            _compiled.add(name)
