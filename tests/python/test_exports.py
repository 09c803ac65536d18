"""Each packaged FMU's shared library exports exactly the FMI 2.0 common and
Co-Simulation API (checklist item 3): importers resolve symbols by name, and anything else
exported (Rust internals, C code of dependencies) could clash with the host's symbols."""
import pathlib
import subprocess
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

# FMI 2.0.5, fmi2Functions.h: the common functions and the Co-Simulation functions.
FMI2_CS_API = """
fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate
fmi2Reset fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger
fmi2SetBoolean fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate
fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate
fmi2GetDirectionalDerivative fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives
fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus
fmi2GetBooleanStatus fmi2GetStringStatus
""".split()


@pytest.mark.parametrize("model", ["AdaptiveJacobianController", "PlanarArmPlant",
                                   "NullController"])
def test_exports_exactly_the_fmi2_cs_api(model, tmp_path):
    with zipfile.ZipFile(ROOT / "target" / "fmu" / f"{model}.fmu") as fmu:
        names = fmu.namelist()
        assert "modelDescription.xml" in names
        library = f"binaries/linux64/{model}.so"
        assert library in names
        fmu.extract(library, tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / library)],
                         capture_output=True, text=True, check=True).stdout
    exported = {line.split()[-1] for line in out.splitlines() if line.strip()}
    assert len(FMI2_CS_API) == 34
    assert exported == set(FMI2_CS_API), (
        f"missing: {sorted(set(FMI2_CS_API) - exported)}, "
        f"extra: {sorted(exported - set(FMI2_CS_API))}")
