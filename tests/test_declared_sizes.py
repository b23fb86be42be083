"""Sizes a file declares are bounded before anything is allocated: an FMU's FMI 3.0 Dimension and
an SSD's array connector of a billion elements are refused, naming the file, the variable and the size."""

import pytest

from foreign_fmus import build
from helpers import edited_ssp
from phantom_cosim.master.ssp import SystemDescriptionError, load_system
from phantom_cosim.master.ssp.components import read_component


def test_an_fmi3_array_of_two_billion_elements_is_refused_before_it_is_allocated(tmp_path):
    fmu = build("types3", tmp_path)

    def huge(name, data):
        return data.replace(b'<Dimension start="3"/>', b'<Dimension start="2000000000"/>', 1) \
            if name == "modelDescription.xml" else data
    big = edited_ssp(fmu, tmp_path / "big.fmu", huge)
    with pytest.raises(SystemDescriptionError) as refused:
        read_component("c", big, "big.fmu")
    assert str(refused.value) == ("component c: big.fmu: variable vec_in: 2000000000 = 2,000,000,000 elements, "
                                  "more than the 100,000 an array may have here")


def test_an_array_connector_of_a_billion_elements_is_refused_naming_it(native_ssp, tmp_path):
    connector = b'<ssd:Connector name="big" kind="output"><ssc:Real/><ssc:Dimension size="1000000000"/></ssd:Connector>'

    def huge(name, data):
        return data.replace(b"<ssd:Connectors>", b"<ssd:Connectors>" + connector, 1) \
            if name == "SystemStructure.ssd" else data
    with pytest.raises(SystemDescriptionError) as refused:
        load_system(edited_ssp(native_ssp, tmp_path / "big.ssp", huge))
    assert str(refused.value) == ("component planner: array connector big: 1000000000 = 1,000,000,000 elements, "
                                  "more than the 100,000 an array may have here")
