"""Each packaged FMU's binaries (linux64 .so and win64 .dll) export exactly the FMI 2.0
common and Co-Simulation API and the FMI 3.0 API (checklist item 3; one binary serves the
FMI 2 and the FMI 3 archive, issue 21, docs/fmi3.md): importers resolve symbols by name, and
anything else exported (Rust internals, C code of dependencies) could clash with the host's
symbols. They also load where they are meant to: the .so needs no glibc symbol version newer
than GLIBC_2.17 (manylinux2014) and only the C runtime; the .dll imports only Windows
system DLLs (no libgcc or libwinpthread DLL to ship); both are small (no debug info)."""
import re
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

# FMI 3.0, fmi3Functions.h: every function (an FMU exports them all, those of the
# interface types it does not support included: fmpy loads every one).
FMI3_API = """
fmi3GetVersion fmi3SetDebugLogging fmi3InstantiateModelExchange
fmi3InstantiateCoSimulation fmi3InstantiateScheduledExecution fmi3FreeInstance
fmi3EnterInitializationMode fmi3ExitInitializationMode fmi3EnterEventMode
fmi3Terminate fmi3Reset fmi3GetFloat32 fmi3GetFloat64 fmi3GetInt8 fmi3GetUInt8
fmi3GetInt16 fmi3GetUInt16 fmi3GetInt32 fmi3GetUInt32 fmi3GetInt64 fmi3GetUInt64
fmi3GetBoolean fmi3GetString fmi3GetBinary fmi3GetClock fmi3SetFloat32 fmi3SetFloat64
fmi3SetInt8 fmi3SetUInt8 fmi3SetInt16 fmi3SetUInt16 fmi3SetInt32 fmi3SetUInt32
fmi3SetInt64 fmi3SetUInt64 fmi3SetBoolean fmi3SetString fmi3SetBinary fmi3SetClock
fmi3GetNumberOfVariableDependencies fmi3GetVariableDependencies fmi3GetFMUState
fmi3SetFMUState fmi3FreeFMUState fmi3SerializedFMUStateSize fmi3SerializeFMUState
fmi3DeserializeFMUState fmi3GetDirectionalDerivative fmi3GetAdjointDerivative
fmi3EnterConfigurationMode fmi3ExitConfigurationMode fmi3GetIntervalDecimal
fmi3GetIntervalFraction fmi3GetShiftDecimal fmi3GetShiftFraction fmi3SetIntervalDecimal
fmi3SetIntervalFraction fmi3SetShiftDecimal fmi3SetShiftFraction fmi3EvaluateDiscreteStates
fmi3UpdateDiscreteStates fmi3EnterContinuousTimeMode fmi3CompletedIntegratorStep
fmi3SetTime fmi3SetContinuousStates fmi3GetContinuousStateDerivatives
fmi3GetEventIndicators fmi3GetContinuousStates fmi3GetNominalsOfContinuousStates
fmi3GetNumberOfEventIndicators fmi3GetNumberOfContinuousStates fmi3EnterStepMode
fmi3GetOutputDerivatives fmi3DoStep fmi3ActivateModelPartition
""".split()

pytestmark = pytest.mark.shipped  # win64 DLLs, glibc 2.17: the shipped FMUs


# The paper FMUs, and one robot FMU per binary (robot{2,3}_{controller,plant}, issue 12).
MODELS = ["AdaptiveJacobianController", "PlanarArmPlant", "NullController",
          "Planar2RController", "Planar2RPlant", "Puma3Controller", "Puma3Plant"]
# The robot FMUs also link the URDF reader (urdf-rs and its XML crates) and the general
# chain algorithms: about 0.7 MB more (Puma3Controller.so 1.25 MB, PlanarArmPlant.so 0.55 MB).
ROBOT_EXTRA_BYTES = 1_000_000


def size_limit(model, paper_limit):
    return paper_limit + (ROBOT_EXTRA_BYTES if model not in MODELS[:3] else 0)

# What a manylinux2014 (glibc 2.17) machine provides for a C runtime.
ALLOWED_NEEDED = {"libc.so.6", "libm.so.6", "libdl.so.2", "libpthread.so.0", "librt.so.1",
                  "ld-linux-x86-64.so.2", "libgcc_s.so.1"}
# DLLs of every Windows installation (Windows 7 and later).
ALLOWED_DLL_IMPORTS = {"kernel32.dll", "ntdll.dll", "msvcrt.dll", "advapi32.dll",
                       "ws2_32.dll", "userenv.dll", "bcrypt.dll", "shell32.dll", "ole32.dll"}


def extract(model, platform, tmp_path):
    suffix = "dll" if platform == "win64" else "so"
    with zipfile.ZipFile(ROOT / "target" / "fmu" / f"{model}.fmu") as fmu:
        names = fmu.namelist()
        assert "modelDescription.xml" in names
        library = f"binaries/{platform}/{model}.{suffix}"
        assert library in names
        fmu.extract(library, tmp_path)
    return tmp_path / library


def check_api(exported):
    assert len(FMI2_CS_API) == 34 and len(FMI3_API) == 75
    api = set(FMI2_CS_API) | set(FMI3_API)
    assert exported == api, (
        f"missing: {sorted(api - exported)}, extra: {sorted(exported - api)}")


@pytest.mark.parametrize("model", MODELS)
def test_linux64_exports_exactly_the_fmi2_cs_and_fmi3_apis(model, tmp_path):
    so = extract(model, "linux64", tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)],
                         capture_output=True, text=True, check=True).stdout
    check_api({line.split()[-1] for line in out.splitlines() if line.strip()})


@pytest.mark.parametrize("model", MODELS)
def test_linux64_needs_glibc_2_17_and_the_c_runtime_only(model, tmp_path):
    so = extract(model, "linux64", tmp_path)
    symbols = subprocess.run(["objdump", "-T", str(so)], capture_output=True, text=True,
                             check=True).stdout
    versions = {tuple(int(p) for p in v.split("."))
                for v in re.findall(r"\bGLIBC_([0-9.]+)\b", symbols)}
    assert versions, "no versioned glibc symbol found: objdump output changed?"
    assert max(versions) <= (2, 17), f"needs GLIBC_{'.'.join(map(str, max(versions)))}"
    other = set(re.findall(r"\b(GLIBCXX_[0-9.]+|CXXABI_[0-9.]+)", symbols))
    assert not other, other
    dynamic = subprocess.run(["readelf", "-d", str(so)], capture_output=True, text=True,
                             check=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", dynamic))
    assert "libc.so.6" in needed
    assert needed <= ALLOWED_NEEDED, f"unexpected NEEDED: {sorted(needed - ALLOWED_NEEDED)}"
    assert so.stat().st_size <= size_limit(model, 1_000_000), f"{so.stat().st_size} bytes"
    sections = subprocess.run(["objdump", "-h", str(so)], capture_output=True, text=True,
                              check=True).stdout
    assert ".debug_info" not in sections and ".gnu_debuglink" in sections


def dll_tables(dll):
    """The export names and imported DLLs from `objdump -p` (PE export/import tables)."""
    out = subprocess.run(["objdump", "-p", str(dll)], capture_output=True, text=True,
                         check=True).stdout
    exports_part = out.split("[Ordinal/Name Pointer] Table", 1)
    assert len(exports_part) == 2, "no export name table in objdump -p output"
    exports = set()
    for line in exports_part[1].splitlines()[1:]:
        m = re.match(r"\s*\[\s*\d+\]\s+(?:\+base\[\s*\d+\]\s+[0-9a-fA-F]+\s+)?(\S+)$", line)
        if not m:
            break
        exports.add(m.group(1))
    imports = {name.lower() for name in re.findall(r"DLL Name: (\S+)", out)}
    return exports, imports


@pytest.mark.parametrize("model", MODELS)
def test_win64_exports_exactly_the_fmi2_cs_and_fmi3_apis_and_imports_only_system_dlls(model, tmp_path):
    dll = extract(model, "win64", tmp_path)
    exports, imports = dll_tables(dll)
    check_api(exports)
    assert "kernel32.dll" in imports
    assert imports <= ALLOWED_DLL_IMPORTS, (
        f"imports DLLs that are not part of Windows: {sorted(imports - ALLOWED_DLL_IMPORTS)}")
    assert dll.stat().st_size <= size_limit(model, 1_500_000), f"{dll.stat().st_size} bytes"
    sections = subprocess.run(["objdump", "-h", str(dll)], capture_output=True, text=True,
                              check=True).stdout
    assert ".debug_info" not in sections and ".gnu_debuglink" in sections
