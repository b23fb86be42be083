"""An FMU instance's end: closed once whatever the number of closes, and its log forgotten, so
that a process running many instances (a sweep worker) keeps nothing of the freed ones."""

from phantom_cosim.master.instances import FmuInstance
from phantom_cosim.master.logs import _log_router, log_callbacks, release_log
from phantom_cosim.master.ssp.components import read_component


def counted(instance, name: str, calls: list[str]) -> None:
    """Count the calls of fmpy's ``name`` on the instance; only the first reaches the FMU (a
    second freeInstance would free its memory twice)."""
    original = getattr(instance.fmu, name)

    def once(*args, **kwargs):
        calls.append(name)
        if calls.count(name) == 1:
            return original(*args, **kwargs)
    setattr(instance.fmu, name, once)


def test_a_second_close_neither_terminates_nor_frees_again(foreign):
    for fixture in ("types2", "types3"):
        instance = FmuInstance(read_component(f"twice_{fixture}", foreign[fixture], fixture))
        instance.initialize(0.0, {})
        calls = []
        counted(instance, "terminate", calls)
        counted(instance, "freeInstance", calls)
        instance.close()
        instance.close()
        assert calls == ["terminate", "freeInstance"], fixture


def test_a_freed_instance_leaves_no_entry_in_the_log_router(foreign):
    router = _log_router()
    for k in range(5):  # instance names a sweep's runs could give
        instance = FmuInstance(read_component(f"run{k}", foreign["types2"], "types2"))
        instance.close()
    assert not [name for name in router.by_name if name.startswith("run")]
    assert not [entry for entry in router.by_key.values() if entry[0].startswith("run")]


def test_a_name_goes_back_to_the_live_instance_of_that_name_when_the_newer_is_freed():
    """By name, messages go to the newest instance; when it is freed, to the one still alive."""
    router = _log_router()
    older_log, newer_log = [], []
    older, _ = log_callbacks("twin", older_log)
    newer, _ = log_callbacks("twin", newer_log)
    router._record(0, b"twin", 0, b"", b"to the newer")
    release_log(newer)
    router._record(0, b"twin", 0, b"", b"to the older")
    release_log(older)
    router._record(0, b"twin", 0, b"", b"to nobody")
    assert (older_log, newer_log) == (["to the older"], ["to the newer"])
    assert "twin" not in router.by_name
