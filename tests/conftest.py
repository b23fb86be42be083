import pytest

from phantom_cosim.build import build_fmus


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """The three FMUs, freshly built from this checkout into a temporary build folder."""
    return build_fmus(tmp_path_factory.mktemp("build"))
