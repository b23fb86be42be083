"""Every FMU build runs the code it carries, whatever else the process has imported.

The bundled code lives under ``phantom_cosim_<digest>``: not the installed project's names,
not another build's. Each case runs in a fresh interpreter, as a host would.
"""

import json
import subprocess
import sys
import textwrap

import pytest

from phantom_cosim.fmu.build import FMU_SOURCE_DIR, build_block_fmu

STEP_PLANT = textwrap.dedent("""
    import json, sys
    from phantom_cosim.master.single_fmu import SingleFmu

    def tip_after_steps(path, name):
        fmu = SingleFmu(path, instance_name=name)
        for k in range(20):
            fmu.set_vector("tau", [0.05, -0.02, 0.01])
            fmu.step(k * 1e-3, 1e-3)
        tip = fmu.get_vector("p").tolist()
        fmu.close()
        return tip
""")


def run_python(code: str, *args) -> dict:
    completed = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True,
                               timeout=300)
    assert completed.returncode == 0, completed.stderr[-3000:]
    return json.loads(completed.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def halved_torque_plant(tmp_path_factory):
    """A second build of PhantomPlant (same names, same interface) that applies half the torque."""
    work = tmp_path_factory.mktemp("variant")
    script = work / "phantom_plant.py"
    source = (FMU_SOURCE_DIR / "plant" / "phantom_plant.py").read_text()
    applied = "integrate_held_torque(self.robot, self.q, self.qd, tau,"
    assert applied in source
    script.write_text(source.replace(applied, "integrate_held_torque(self.robot, self.q, self.qd, 0.5 * tau,"))
    return build_block_fmu([script], "PhantomPlant", work / "PhantomPlant.fmu")


def test_two_builds_of_one_fmu_in_one_process_each_run_their_own_code(fmus, halved_torque_plant):
    alone = [run_python(STEP_PLANT + "print(json.dumps(tip_after_steps(sys.argv[1], 'x')))", path)
             for path in (fmus["plant"], halved_torque_plant)]
    assert alone[0] != alone[1]
    together = run_python(STEP_PLANT + "print(json.dumps([tip_after_steps(sys.argv[1], 'a'), "
                                       "tip_after_steps(sys.argv[2], 'b')]))", fmus["plant"], halved_torque_plant)
    assert together == alone


def test_an_fmu_whose_bundled_code_was_edited_after_its_build_is_refused_even_after_the_original(fmus, tmp_path):
    """Edited inside the zip, the code keeps its package's name: a process that loaded the
    original first would run the original. Either way the edited FMU is refused, named."""
    import zipfile

    from helpers import edited_ssp

    edited = edited_ssp(fmus["plant"], tmp_path / "PhantomPlant.fmu", lambda name, data: data.replace(
        b"0.5 * tau", b"tau").replace(b"integrate_held_torque(self.robot, self.q, self.qd, tau,",
                                       b"integrate_held_torque(self.robot, self.q, self.qd, 0.5 * tau,")
        if name.endswith("/phantom_plant.py") else data)
    with zipfile.ZipFile(fmus["plant"]) as original, zipfile.ZipFile(edited) as changed:
        assert [n for n in original.namelist() if original.read(n) != changed.read(n)][0].endswith("phantom_plant.py")
    report = run_python(STEP_PLANT + textwrap.dedent("""
        outcomes = []
        for path in sys.argv[1:]:
            try:
                outcomes.append(tip_after_steps(path, 'x'))
            except Exception as error:
                outcomes.append(str(error))
        print(json.dumps(outcomes))
    """), edited, fmus["plant"], edited)
    refused = "x: the code in resources/phantom_cosim_"
    assert refused in report[0] and "was changed after the build" in report[0]
    assert isinstance(report[1], list)  # the original runs
    assert refused in report[2]  # and the edited one is still refused


def test_the_fmu_runs_its_bundled_model_not_the_one_the_process_imported(fmus):
    """The master's own process has the installed phantom_cosim.model; the FMU must not use it."""
    reference = run_python(STEP_PLANT + "print(json.dumps(tip_after_steps(sys.argv[1], 'x')))", fmus["plant"])
    sabotaged = run_python(textwrap.dedent("""
        import phantom_cosim.model as installed

        def not_the_bundled_integrator(*args, **kwargs):
            raise RuntimeError("the FMU ran the installed project's integrator")

        installed.integrate_held_torque = not_the_bundled_integrator
    """) + STEP_PLANT + textwrap.dedent("""
        tip = tip_after_steps(sys.argv[1], 'x')
        bundled = sorted(n for n in sys.modules if n.startswith("phantom_cosim_") and n.endswith(".phantom_plant"))
        print(json.dumps({"tip": tip, "modules": bundled}))
    """), fmus["plant"])
    assert sabotaged["tip"] == reference
    assert len(sabotaged["modules"]) == 1


def test_a_python_host_that_loads_an_fmu_first_can_still_import_the_project_and_pythonfmu(fmus):
    """fmpy unpacks the FMU into a temporary folder and deletes it after the run; the project's
    package and pythonfmu (which the FMU carries too) must still be the installed ones."""
    import pythonfmu

    import phantom_cosim
    report = run_python(textwrap.dedent("""
        import json, sys
        from fmpy import simulate_fmu
        simulate_fmu(sys.argv[1], stop_time=0.01)
        loaded_before = sorted(name for name in ("phantom_cosim", "pythonfmu") if name in sys.modules)
        import phantom_cosim.master.run, pythonfmu
        print(json.dumps({"loaded_before": loaded_before, "project": phantom_cosim.__file__,
                          "pythonfmu": pythonfmu.__file__}))
    """), fmus["plant"])
    assert report["loaded_before"] == []
    assert report["project"] == phantom_cosim.__file__ and report["pythonfmu"] == pythonfmu.__file__


def test_bundled_imports_become_relative_and_keep_their_lines():
    from phantom_cosim.fmu.bundle import BundleError, _relative_imports

    source = 'label = "ü"; from phantom_cosim.model import (a,\n    b)  # ü\nfrom phantom_plant import P\nimport os\n'
    rewritten = _relative_imports(source, 1, {"phantom_plant"}, "model/x.py")
    assert rewritten.splitlines() == ['label = "ü"; from ..model import a, b', "  # ü",
                                      "from ..phantom_plant import P", "import os"]
    with pytest.raises(BundleError, match="a plain 'import' cannot be made relative"):
        _relative_imports("import phantom_cosim.model\n", 0, set(), "x.py")
    with pytest.raises(BundleError, match="phantom_cosim.master.run is not carried by an FMU"):
        _relative_imports("from phantom_cosim.master.run import simulate\n", 0, set(), "x.py")
