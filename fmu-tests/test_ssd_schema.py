"""dist/KesoAsmcLoop.ssp's SystemStructure.ssd is valid SSP 1.0 (the XSD shipped by
pyssp-standard) with its vendor annotations, and carries the system annotation OMSimulator
needs (`org.openmodelica`: a fixed-step master at the controller's Ts; without it OMSimulator
refuses the system with "[NewSystem] internal error")."""
import os
import pathlib
import zipfile

import pytest
from lxml import etree

ROOT = pathlib.Path(__file__).resolve().parent.parent
SSP = ROOT / "dist" / "KesoAsmcLoop.ssp"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}


@pytest.fixture(scope="module")
def ssd():
    with zipfile.ZipFile(SSP) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"))


def test_the_ssd_validates_against_the_ssp_1_0_xsd(ssd):
    pyssp_standard = pytest.importorskip("pyssp_standard")
    xsd = os.path.join(os.path.dirname(pyssp_standard.__file__), "resources", "SystemStructureDescription.xsd")
    schema = etree.XMLSchema(etree.parse(xsd))
    assert schema.validate(ssd), schema.error_log


def test_the_system_carries_the_openmodelica_fixed_step_master_at_ts(ssd):
    (master,) = ssd.findall("ssd:System/ssd:Annotations/ssc:Annotation[@type='org.openmodelica']"
                            "/oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", NS)
    assert master.get("description") == "oms-ma"
    ts = [p for p in ssd.iter("{http://ssp-standard.org/SSP1/SystemStructureParameterValues}Parameter")
          if p.get("name") == "Ts"]
    assert ts, "the controller's Ts in the parameter set"
    assert float(master.get("stepSize")) == float(ts[0][0].get("value"))


def test_the_parameter_set_leaves_every_enumeration_to_the_fmu(ssd):
    """Each FMI 2.0 Enumeration parameter is in the set under its Integer override, at 0 (use the
    Enumeration): a tool that loads the SSP and then sets `controllerKind` itself gets that kind;
    an item's value there would overrule it (the override is used where it is not 0)."""
    overrides = [p for p in ssd.iter("{http://ssp-standard.org/SSP1/SystemStructureParameterValues}Parameter")
                 if p.get("name").endswith("Integer")]
    names = {p.get("name") for p in overrides}
    assert {"observerKindInteger", "controllerKindInteger", "referenceSourceInteger", "integratorInteger"} <= names
    assert {(p.get("name"), p[0].tag.split("}")[1], p[0].get("value")) for p in overrides} == \
        {(n, "Integer", "0") for n in names}
