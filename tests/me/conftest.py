import pytest

from cosim.testing.mefmu import build_me_fmu


@pytest.fixture(scope="session")
def me_fmus(fmu_dir):
    """{(model, fmi version): path} of the Model Exchange test FMUs (C, built once)."""
    return {(k, v): build_me_fmu(k, v, fmu_dir) for k in ("vdp", "ball", "stair") for v in (2, 3)}
