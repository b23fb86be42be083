"""A serialized FMU state with any one bit flipped is refused, in every block and flavour.

The serialized record, header included, carries a checksum that is checked before anything of
it is used: each of its bits flipped in turn must be refused with fmi2Error/fmi3Error and a
message saying why, and the instance must still give the outputs it gave before.
"""

import re

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback

from phantom_cosim.cache import unpacked
from phantom_cosim.master.logs import log_callbacks, release_log

H = 1e-3
# The records begin with a magic text ("phantom-cosim FMU state, v2" and its NUL): a flip
# there makes the record no phantom-cosim state at all, one anywhere else a damaged state.
MAGIC_SIZES = {"fmus": 28, "native_fmus": 28, "fmi3_fmus": 28}  # one record format (the shells')
DAMAGED = r": the state cannot be used: it is damaged \(checksum mismatch\)"
FOREIGN = r": the state cannot be used: it was not saved by a phantom-cosim FMU"


class Stepped:
    """One instance of an FMI 2.0 or 3.0 FMU stepped 20 times with changing inputs (so that its
    state holds a history), its Real outputs and its messages."""

    def __init__(self, path, version):
        description = read_model_description(str(path))
        self.version, self.log, self._key = version, [], None
        arguments = dict(guid=description.guid, unzipDirectory=str(unpacked(path)),
                         modelIdentifier=description.coSimulation.modelIdentifier, instanceName="damage")
        real = "Real" if version == "2.0" else "Float64"
        size = {v.valueReference: int(np.prod([int(d.start) for d in v.dimensions])) for v in
                description.modelVariables}
        outputs = [v.valueReference for v in description.modelVariables
                   if v.causality == "output" and v.type == real]
        inputs = [v.valueReference for v in description.modelVariables if v.causality == "input" and v.type == real]
        if version == "2.0":
            self.fmu = FMU2Slave(**arguments)
            self._key, callbacks = log_callbacks("damage", self.log)
            self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
            self.read_outputs = lambda: list(self.fmu.getReal(outputs))
            self.set_inputs = lambda value: self.fmu.setReal(inputs, [value] * len(inputs))
            self.get_state, self.free_state = self.fmu.getFMUstate, self.fmu.freeFMUstate
            self.serialize, self.deserialize_call = self.fmu.serializeFMUstate, self.fmu.deSerializeFMUstate
        else:
            self.fmu = FMU3Slave(**arguments)
            self._logger = fmi3LogMessageCallback(lambda environment, status, category, message:
                                                  self.log.append(message.decode()))
            self.fmu.instantiate(loggingOn=True, logMessage=self._logger)
            self.fmu.enterInitializationMode(startTime=0.0)
            count = sum(size[vr] for vr in outputs)
            self.read_outputs = lambda: list(self.fmu.getFloat64(outputs, count))
            self.set_inputs = lambda value: self.fmu.setFloat64(inputs, [value] * sum(size[vr] for vr in inputs))
            self.get_state, self.free_state = self.fmu.getFMUState, self.fmu.freeFMUState
            self.serialize, self.deserialize_call = self.fmu.serializeFMUState, self.fmu.deserializeFMUState
        self.fmu.exitInitializationMode()
        for k in range(20):
            if inputs:
                self.set_inputs(0.01 * (1 + 0.1 * k))
            self.fmu.doStep(k * H, H)

    def serialized_state(self) -> bytes:
        state = self.get_state()
        blob = bytes(self.serialize(state))
        self.free_state(state)
        return blob

    def deserialize(self, blob: bytes) -> bool:
        """Whether the FMU takes ``blob`` (a state it takes is freed at once)."""
        try:
            self.free_state(self.deserialize_call(blob))
        except FMICallException as error:
            assert error.status == 3
            return False
        return True

    def close(self):
        self.fmu.freeInstance()
        if self._key is not None:
            release_log(self._key)


FLAVOURS = {"pythonfmu": ("fmus", "2.0"), "native-fmi2": ("native_fmus", "2.0"), "native-fmi3": ("fmi3_fmus", "3.0")}


@pytest.mark.parametrize("block", ["planner", "controller", "plant"])
@pytest.mark.parametrize("flavour_name", FLAVOURS)
def test_every_single_bit_flip_of_a_serialized_state_is_refused(request, flavour_name, block):
    fixture, version = FLAVOURS[flavour_name]
    instance = Stepped(request.getfixturevalue(fixture)[block], version)
    blob = instance.serialized_state()
    assert instance.deserialize(blob)  # the intact record is taken
    outputs = instance.read_outputs()
    accepted, unexplained, changed = [], [], []
    for bit in range(8 * len(blob)):
        flipped = bytearray(blob)
        flipped[bit // 8] ^= 1 << (bit % 8)
        instance.log.clear()
        if instance.deserialize(bytes(flipped)):
            accepted.append(bit)
        elif not any(re.search(FOREIGN if bit // 8 < MAGIC_SIZES[fixture] else DAMAGED, line)
                     for line in instance.log):
            unexplained.append((bit, list(instance.log)))
        if instance.read_outputs() != outputs:
            changed.append(bit)
    instance.close()
    assert not accepted, (f"{len(accepted)} of {8 * len(blob)} single-bit flips accepted, in bytes "
                          f"{sorted({bit // 8 for bit in accepted})[:20]}...")
    assert not unexplained, unexplained[:3]
    assert not changed, f"the outputs changed after the flips of bits {changed[:10]}"
