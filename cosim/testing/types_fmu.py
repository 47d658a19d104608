"""Build the C "all types" test FMUs (FMI 2.0 ``AllTypes`` and FMI 3.0 ``AllTypes3``) at test time.

Both offer Co-Simulation and Model Exchange (no continuous state, no event indicator: under
Model Exchange k stays 0 and every output echoes its source as it reads now).

A reference-style feedthrough: every input type is echoed to an output, computed when read
from the current input and the number k of completed ``doStep`` calls (see
``cosim/testing/types/types_core.h``): numbers ``in + k`` (wrapping like the C type),
Boolean ``in xor (k odd)``, Enumeration ``in``, String ``"<in>/<k>"``, Binary ``in`` plus one
byte ``k``. FMI 3 adds Float32, Int8..UInt64 (starts beyond 2^53), Binary, a 1-D and a 2-D
array, and an array sized by a structural parameter. ``guarded_in`` returns Fatal on every
set call. :func:`expected_output` gives the value an output must have after k steps.

One table per FMI version generates both modelDescription.xml and the C variable table
(``types_vars.h``), so binary and description cannot disagree; one gcc call per FMU.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

from .cfmu import STUBS, compile_library, pack_fmu

TYPES_DIR = Path(__file__).parent / "types"


@dataclass(frozen=True)
class TVar:
    name: str
    vr: int
    type: str  # FMI 3 type name (FMI 2: Real/Integer/Boolean/String/Enumeration)
    causality: str  # input / output / parameter / structuralParameter / steps (output)
    start: object = None  # a value, or a list for arrays
    dims: tuple = ()  # ints, or a str naming a structural parameter
    src: str | None = None  # the variable an output echoes
    variability: str | None = None
    guarded: bool = False


U64_START = 18446744073709551600  # 2^64 - 16
I64_START = 9007199254740993  # 2^53 + 1: a float64 rounds it

FMI3_VARS: tuple[TVar, ...] = (
    TVar("n", 1, "UInt64", "structuralParameter", 3, variability="fixed"),
    TVar("Float64_in", 2, "Float64", "input", 1.5),
    TVar("Float64_out", 3, "Float64", "output", src="Float64_in"),
    TVar("Float32_in", 4, "Float32", "input", 0.25),
    TVar("Float32_out", 5, "Float32", "output", src="Float32_in"),
    TVar("Int8_in", 6, "Int8", "input", -100),
    TVar("Int8_out", 7, "Int8", "output", src="Int8_in"),
    TVar("UInt8_in", 8, "UInt8", "input", 200),
    TVar("UInt8_out", 9, "UInt8", "output", src="UInt8_in"),
    TVar("Int16_in", 10, "Int16", "input", -30000),
    TVar("Int16_out", 11, "Int16", "output", src="Int16_in"),
    TVar("UInt16_in", 12, "UInt16", "input", 60000),
    TVar("UInt16_out", 13, "UInt16", "output", src="UInt16_in"),
    TVar("Int32_in", 14, "Int32", "input", -2000000000),
    TVar("Int32_out", 15, "Int32", "output", src="Int32_in"),
    TVar("UInt32_in", 16, "UInt32", "input", 4000000000),
    TVar("UInt32_out", 17, "UInt32", "output", src="UInt32_in"),
    TVar("Int64_in", 18, "Int64", "input", I64_START),
    TVar("Int64_out", 19, "Int64", "output", src="Int64_in"),
    TVar("UInt64_in", 20, "UInt64", "input", U64_START),
    TVar("UInt64_out", 21, "UInt64", "output", src="UInt64_in"),
    TVar("Boolean_in", 22, "Boolean", "input", False),
    TVar("Boolean_out", 23, "Boolean", "output", src="Boolean_in"),
    TVar("Enumeration_in", 24, "Enumeration", "input", 2),
    TVar("Enumeration_out", 25, "Enumeration", "output", src="Enumeration_in"),
    TVar("String_in", 26, "String", "input", "hello"),
    TVar("String_out", 27, "String", "output", src="String_in"),
    TVar("Binary_in", 28, "Binary", "input", b"foo"),
    TVar("Binary_out", 29, "Binary", "output", src="Binary_in"),
    TVar("vec_in", 30, "Float64", "input", [1.0, 2.0, 3.0], dims=(3,)),
    TVar("vec_out", 31, "Float64", "output", dims=(3,), src="vec_in"),
    TVar("mat_in", 32, "Int32", "input", [1, 2, 3, 4, 5, 6], dims=(2, 3)),
    TVar("mat_out", 33, "Int32", "output", dims=(2, 3), src="mat_in"),
    TVar("var_in", 34, "Float64", "input", [10.0, 20.0, 30.0], dims=("n",)),
    TVar("var_out", 35, "Float64", "output", dims=("n",), src="var_in"),
    TVar("guarded_in", 36, "Float64", "input", 0.0, guarded=True),
    TVar("steps", 37, "Int32", "steps"),
    TVar("label", 38, "String", "parameter", "Set me!", variability="tunable"),
    TVar("label_out", 39, "String", "output", src="label"),
    TVar("big", 40, "Int64", "parameter", 0, variability="tunable"),
    TVar("big_out", 41, "Int64", "output", src="big"),
)

FMI2_VARS: tuple[TVar, ...] = (
    TVar("Real_in", 2, "Float64", "input", 1.5),
    TVar("Real_out", 3, "Float64", "output", src="Real_in"),
    TVar("Integer_in", 14, "Int32", "input", -2000000000),
    TVar("Integer_out", 15, "Int32", "output", src="Integer_in"),
    TVar("Boolean_in", 22, "Boolean", "input", False),
    TVar("Boolean_out", 23, "Boolean", "output", src="Boolean_in"),
    TVar("Enumeration_in", 24, "Enumeration", "input", 2),
    TVar("Enumeration_out", 25, "Enumeration", "output", src="Enumeration_in"),
    TVar("String_in", 26, "String", "input", "hello"),
    TVar("String_out", 27, "String", "output", src="String_in"),
    *(TVar(f"x[{i}]", 49 + i, "Float64", "input", float(i)) for i in (1, 2, 3)),
    *(TVar(f"y[{i}]", 52 + i, "Float64", "output", src=f"x[{i}]") for i in (1, 2, 3)),
    TVar("guarded_in", 36, "Float64", "input", 0.0, guarded=True),
    TVar("steps", 37, "Int32", "steps"),
    TVar("label", 38, "String", "parameter", "Set me!", variability="tunable"),
    TVar("label_out", 39, "String", "output", src="label"),
)

_FMI2_TYPE = {
    "Float64": "Real",
    "Int32": "Integer",
    "Boolean": "Boolean",
    "String": "String",
    "Enumeration": "Enumeration",
}
_C_TYPE = {
    "Float64": "T_F64",
    "Float32": "T_F32",
    "Int8": "T_I8",
    "UInt8": "T_U8",
    "Int16": "T_I16",
    "UInt16": "T_U16",
    "Int32": "T_I32",
    "UInt32": "T_U32",
    "Int64": "T_I64",
    "UInt64": "T_U64",
    "Boolean": "T_BOOL",
    "Enumeration": "T_ENUM",
    "String": "T_STR",
    "Binary": "T_BIN",
}
_C_CAUS = {
    "input": "C_INPUT",
    "output": "C_OUTPUT",
    "parameter": "C_PARAMETER",
    "structuralParameter": "C_STRUCTURAL",
    "steps": "C_STEPS",
}


@dataclass(frozen=True)
class _Spec:
    model_identifier: str
    token: str
    source: str
    platform: str
    variables: tuple


_SPECS = {
    2: _Spec("AllTypes", "{8d2f1a3c-0b7e-4c55-9a61-3e2f7d9b1c20}", "types2.c", "linux64", FMI2_VARS),
    3: _Spec("AllTypes3", "{8d2f1a3c-0b7e-4c55-9a61-3e2f7d9b1c30}", "types3.c", "x86_64-linux", FMI3_VARS),
}


def _size(v: TVar, table) -> int:
    by_name = {x.name: x for x in table}
    return math.prod(int(by_name[d].start) if isinstance(d, str) else d for d in v.dims) if v.dims else 1


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, bytes):
        return value.hex()
    if isinstance(value, (list, tuple)):
        return " ".join(_fmt(x) for x in value)
    return repr(value) if isinstance(value, float) else str(value)


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _vars_header(table) -> str:
    """types_vars.h: the VARS table and the start values."""
    rows, inits, first = [], [], 0
    index = {v.name: i for i, v in enumerate(table)}
    for v in table:
        n = _size(v, table)
        src = index[v.src] if v.src else -1
        rows.append(
            f"    {{{v.vr}u, {_C_TYPE[v.type]}, {_C_CAUS[v.causality]}, {n}, {first}, {src}, "
            f"{int(v.guarded)}}},  /* {v.name} */"
        )
        if v.start is not None:
            starts = v.start if isinstance(v.start, list) else [v.start] * n
            for k, s in enumerate(starts):
                slot = first + k
                if v.type == "String":
                    inits.append(f'    snprintf(v[{slot}].s, STR_MAX, "%s", {_c_string(s)});')
                elif v.type == "Binary":
                    escaped = "".join(f"\\x{b:02x}" for b in s)
                    inits.append(
                        f'    memcpy(v[{slot}].b, "{escaped}", {len(s)}); v[{slot}].blen = {len(s)};'
                    )
                elif v.type in ("Float64", "Float32"):
                    inits.append(f"    v[{slot}].f = {float(s)!r};")
                elif v.type == "UInt64":
                    inits.append(f"    v[{slot}].i = (int64_t){int(s)}ULL;")
                else:
                    inits.append(f"    v[{slot}].i = {int(s)}LL;")
        first += n
    return (
        f"#define NVARS {len(table)}\n#define NELEMS {first}\n"
        f"static const VarInfo VARS[NVARS] = {{\n" + "\n".join(rows) + "\n};\n"
        "static void init_values(Value *v)\n{\n" + "\n".join(inits) + "\n}\n"
    )


def _model_description(fmi_version: int) -> bytes:
    spec = _SPECS[fmi_version]
    fmi3 = fmi_version == 3
    table = spec.variables
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "3.0" if fmi3 else "2.0",
            "modelName": spec.model_identifier,
            ("instantiationToken" if fmi3 else "guid"): spec.token,
            "description": "Every variable type echoed to an output (cosim test FMU)",
            "generationTool": "cosim.testing.types_fmu",
            "variableNamingConvention": "structured",
        },
    )
    ET.SubElement(root, "ModelExchange", {"modelIdentifier": spec.model_identifier})
    ET.SubElement(
        root,
        "CoSimulation",
        {"modelIdentifier": spec.model_identifier, "canHandleVariableCommunicationStepSize": "true"},
    )
    types = ET.SubElement(root, "TypeDefinitions")
    if fmi3:
        et = ET.SubElement(types, "EnumerationType", {"name": "Options"})
    else:
        et = ET.SubElement(ET.SubElement(types, "SimpleType", {"name": "Options"}), "Enumeration")
    for i, item in enumerate(("one", "two", "three"), 1):
        ET.SubElement(et, "Item", {"name": item, "value": str(i)})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0", "stopTime": "1", "stepSize": "0.1"})
    mv = ET.SubElement(root, "ModelVariables")
    if fmi3:
        ET.SubElement(
            mv,
            "Float64",
            {"name": "time", "valueReference": "0", "causality": "independent", "variability": "continuous"},
        )
    index, by_name = {}, {v.name: v for v in table}
    for pos, v in enumerate(table, 1):
        index[v.name] = pos
        _md_variable(mv, v, by_name, fmi3)
    _md_structure(root, table, index, by_name, fmi3)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _md_variable(mv: ET.Element, v: TVar, by_name: dict[str, TVar], fmi3: bool) -> None:
    """One variable of the table in ModelVariables (FMI 3: with its start element and
    dimensions; ``by_name`` resolves a dimension given by a structural parameter)."""
    caus = "output" if v.causality == "steps" else v.causality
    var = v.variability or ("continuous" if v.type in ("Float64", "Float32") else "discrete")
    attrs = {"name": v.name, "valueReference": str(v.vr), "causality": caus, "variability": var}
    if v.causality == "parameter" or v.causality == "structuralParameter":
        attrs["initial"] = "exact"
    tattrs = {}
    if v.type == "Enumeration":
        tattrs["declaredType"] = "Options"
    if fmi3:
        if v.start is not None and v.type not in ("String", "Binary"):
            tattrs["start"] = _fmt(v.start)
        el = ET.SubElement(mv, v.type, {**attrs, **tattrs})
        if v.start is not None and v.type in ("String", "Binary"):
            ET.SubElement(el, "Start", {"value": _fmt(v.start)})
        for d in v.dims:
            if isinstance(d, str):
                ET.SubElement(el, "Dimension", {"valueReference": str(by_name[d].vr)})
            else:
                ET.SubElement(el, "Dimension", {"start": str(d)})
    else:
        if v.start is not None:
            tattrs["start"] = _fmt(v.start)
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        ET.SubElement(sv, _FMI2_TYPE[v.type], tattrs)


def _md_structure(
    root: ET.Element, table: tuple[TVar, ...], index: dict[str, int], by_name: dict[str, TVar], fmi3: bool
) -> None:
    """ModelStructure: the outputs (the echoes and the step counter), each depending on its
    source variable, as outputs and initial unknowns."""
    outputs = [v for v in table if v.causality in ("output", "steps")]

    def ref(name):
        return str(by_name[name].vr if fmi3 else index[name])

    ms = ET.SubElement(root, "ModelStructure")
    if fmi3:
        for v in outputs:
            ET.SubElement(
                ms, "Output", {"valueReference": str(v.vr), "dependencies": ref(v.src) if v.src else ""}
            )
        for v in outputs:
            ET.SubElement(
                ms,
                "InitialUnknown",
                {"valueReference": str(v.vr), "dependencies": ref(v.src) if v.src else ""},
            )
    else:
        outs = ET.SubElement(ms, "Outputs")
        for v in outputs:
            ET.SubElement(
                outs, "Unknown", {"index": str(index[v.name]), "dependencies": ref(v.src) if v.src else ""}
            )
        inits = ET.SubElement(ms, "InitialUnknowns")
        for v in outputs:
            ET.SubElement(
                inits, "Unknown", {"index": str(index[v.name]), "dependencies": ref(v.src) if v.src else ""}
            )


def build_types_fmu(fmi_version: int, out_dir) -> Path:
    """Compile and pack ``AllTypes.fmu`` (FMI 2.0) or ``AllTypes3.fmu`` (FMI 3.0); cached like
    :func:`cosim.testing.build_msd_fmu` (rebuilt only when a source is newer)."""
    spec = _SPECS[fmi_version]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = out_dir / f"{spec.model_identifier}.fmu"
    sources = [TYPES_DIR / spec.source, TYPES_DIR / "types_core.h", STUBS[fmi_version], Path(__file__)]
    if fmu.exists() and fmu.stat().st_mtime > max(s.stat().st_mtime for s in sources):
        return fmu
    define = "TYPES_TOKEN" if fmi_version == 3 else "TYPES_GUID"
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
        (Path(tmp) / "types_vars.h").write_text(_vars_header(spec.variables))
        lib = Path(tmp) / f"{spec.model_identifier}.so"
        compile_library(
            TYPES_DIR / spec.source,
            lib,
            ("-O1", "-Wall", "-fvisibility=hidden"),
            includes=[tmp, TYPES_DIR],
            defines={define: spec.token},
            libs=(),
        )
        pack_fmu(
            fmu,
            Path(tmp),
            {
                "modelDescription.xml": _model_description(fmi_version),
                f"binaries/{spec.platform}/{lib.name}": lib,
            },
        )
    return fmu


_WIDTH = {
    "Int8": (8, True),
    "UInt8": (8, False),
    "Int16": (16, True),
    "UInt16": (16, False),
    "Int32": (32, True),
    "UInt32": (32, False),
    "Int64": (64, True),
    "UInt64": (64, False),
}


def expected_output(fmi_type: str, value, k: int):
    """What an AllTypes output reads after k steps when its source holds ``value``."""
    if fmi_type in ("Float64", "Real"):
        return value + k
    if fmi_type == "Float32":
        import numpy as np

        return float(np.float32(value + k))
    if fmi_type == "Boolean":
        return bool(value) != bool(k % 2)
    if fmi_type == "Enumeration":
        return value
    if fmi_type == "String":
        return f"{value}/{k}"
    if fmi_type == "Binary":
        return bytes(value) + bytes([k & 0xFF])
    bits, signed = _WIDTH[{"Integer": "Int32"}.get(fmi_type, fmi_type)]
    x = (value + k) % (1 << bits)
    return x - (1 << bits) if signed and x >= (1 << (bits - 1)) else x
