"""Hostile inputs (issue #24): archives that escape or explode, XML that is too big or too
slow, special files, SSP references leading out, scenarios whose Python must not run.

Every case is generated at test time (small on disk: bombs are compressed, sizes lowered with
the documented environment variables where a default-sized case would be slow to build) and
run as ``cosim`` in a child process under a 2 GiB address-space limit, a 1 GiB file-size limit
and a 30 s timeout, with its own TMPDIR, so that a regression fails the test instead of taking
the machine down. Each asserts exit code 2, a one-line ``error:`` naming the file and the limit
or the reason, and that nothing was written outside the output and temporary folders (sentinel
files planted next to the inputs, and a scan for the names the archives try to write).
"""

from __future__ import annotations

import json
import os
import selectors
import socket
import stat
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MEMORY = 2 * 2**30
FILE_SIZE = 2**30
TIMEOUT = 30
TIMINGS: dict[str, float] = {}

WORKER = Path(__file__).with_name("hostile_worker.py")
_RUNNER = f"""
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({MEMORY}, {MEMORY}))
resource.setrlimit(resource.RLIMIT_FSIZE, ({FILE_SIZE}, {FILE_SIZE}))
sys.argv = ["cosim", *sys.argv[1:]]
from cosim.cli.commands import entry_point
entry_point()
"""


class Worker:
    """The limited worker process (hostile_worker.py), restarted after a hang or a crash."""

    def __init__(self):
        self.proc: subprocess.Popen | None = None

    def _start(self) -> None:
        env = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1"}
        self.proc = subprocess.Popen(
            [sys.executable, str(WORKER), str(MEMORY), str(FILE_SIZE)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
            cwd=ROOT,
            text=True,
        )
        self._read("@@ready@@", 120)

    def _read(self, marker: str, timeout: float) -> str:
        assert self.proc is not None and self.proc.stdout is not None
        deadline = time.monotonic() + timeout
        with selectors.DefaultSelector() as sel:
            sel.register(self.proc.stdout, selectors.EVENT_READ)
            while True:
                left = deadline - time.monotonic()
                if left <= 0 or not sel.select(left):
                    self.stop()
                    raise AssertionError(f"cosim did not answer within {timeout} s (killed)")
                line = self.proc.stdout.readline()
                if not line:
                    rc = self.proc.wait()
                    self.proc = None
                    raise AssertionError(f"the worker died (exit {rc}): over the memory or file-size limit?")
                if line.startswith(marker):
                    return line[len(marker) :]

    def call(self, argv, cwd, env, tmp) -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        assert self.proc is not None and self.proc.stdin is not None
        self.proc.stdin.write(json.dumps({"argv": argv, "cwd": cwd, "env": env, "tmp": tmp}) + "\n")
        self.proc.stdin.flush()
        return json.loads(self._read("@@result@@ ", TIMEOUT))

    def stop(self) -> None:
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()
            self.proc = None


@pytest.fixture(scope="module")
def worker():
    w = Worker()
    yield w
    w.stop()


MD2 = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{{g}}" {attrs}>
<CoSimulation modelIdentifier="m"/>
<ModelVariables>
<ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
</ModelVariables>
<ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>
"""


def md2(attrs: str = "") -> str:
    return MD2.format(attrs=attrs)


# -- the harness --------------------------------------------------------------------------------
class Case:
    """A folder for one hostile case: inputs, sentinels, a private TMPDIR, an output folder."""

    def __init__(self, root: Path, worker: Worker):
        self.root, self.worker = root, worker
        self.inputs = root / "inputs"
        self.tmp = root / "tmp"
        self.out = root / "out"
        for p in (self.inputs, self.tmp):
            p.mkdir(parents=True)
        self.sentinels = {root / "sentinel.txt": b"keep", self.inputs / "sentinel.txt": b"keep"}
        for path, data in self.sentinels.items():
            path.write_bytes(data)

    def snapshot(self) -> dict[str, tuple]:
        """Every file outside tmp/ and out/, with its size and mtime."""
        found = {}
        for dirpath, dirnames, filenames in os.walk(self.root):
            here = Path(dirpath)
            if here == self.root:
                dirnames[:] = [d for d in dirnames if d not in ("tmp", "out")]
            for name in filenames + dirnames:
                st = os.lstat(here / name)
                found[str((here / name).relative_to(self.root))] = (st.st_mode, st.st_size, st.st_mtime_ns)
        return found

    def cosim(self, *args: str, env: dict | None = None, name: str = "", real: bool = False):
        """``cosim ARGS`` in the limited worker (``real``: a fresh ``cosim`` process through
        its console entry point, the supervisor included); the sentinels checked after."""
        if args[0] == "run":
            args = (*args, "--out", str(self.out), "--no-progress")
        before = self.snapshot()
        env = {"TMPDIR": str(self.tmp), **(env or {})}
        if real:
            t0 = time.perf_counter()
            proc = subprocess.run(
                [sys.executable, "-c", _RUNNER, *args],
                cwd=self.inputs,
                env={**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1", **env},
                capture_output=True,
                text=True,
                timeout=TIMEOUT,
            )
            seconds = time.perf_counter() - t0
        else:
            r = self.worker.call(list(args), str(self.inputs), env, str(self.tmp))
            proc = subprocess.CompletedProcess(args, r["code"], r["stdout"], r["stderr"])
            seconds = r["seconds"]
        TIMINGS[name or " ".join(args)[:60]] = seconds
        assert self.snapshot() == before, "cosim wrote or changed files outside --out and TMPDIR"
        for path, data in self.sentinels.items():
            assert path.read_bytes() == data
        return proc


def refused(proc: subprocess.CompletedProcess, *fragments: str) -> str:
    err = proc.stderr
    assert proc.returncode == 2, f"exit {proc.returncode}\nstdout: {proc.stdout}\nstderr: {err}"
    assert err.startswith("error: "), err
    assert "Traceback" not in err and "internal error" not in err, err
    assert len(err.strip().splitlines()) <= 3, err
    for fragment in fragments:
        assert fragment in err, f"expected {fragment!r} in:\n{err}"
    return err


@pytest.fixture
def case(tmp_path, worker):
    return Case(tmp_path / "case", worker)


def no_file_named(name: str, *roots: Path) -> None:
    for root in roots:
        for dirpath, dirnames, filenames in os.walk(root):
            assert name not in filenames and name not in dirnames, f"{name} written in {dirpath}"


def fmu(path: Path, members: list[tuple], md: str | bytes | None = None) -> Path:
    """An FMU with modelDescription.xml (unless ``md`` is None and a member provides it) and
    ``members``: (name or ZipInfo, bytes)."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        if md is not None:
            zf.writestr("modelDescription.xml", md)
        for name, data in members:
            zf.writestr(name, data)
    return path


def special(name: str, mode: int) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    info.create_system = 3
    info.external_attr = mode << 16
    return info


# -- 2. archive confinement -------------------------------------------------------------------------
@pytest.mark.parametrize(
    "member, fragment",
    [
        ("/abs_sentinel_x.txt", "is an absolute path"),
        ("../../escape_sentinel_x.txt", "contains '..'"),
        ("resources/../../../escape_sentinel_x.txt", "contains '..'"),
        ("C:\\escape_sentinel_x.txt", "is an absolute path"),
    ],
    ids=["absolute", "dotdot", "nested-dotdot", "drive"],
)
def test_fmu_member_escaping_is_refused(case, member, fragment):
    path = fmu(case.inputs / "evil.fmu", [(member, b"x")], md2())
    for command in ("validate", "run"):
        err = refused(case.cosim(command, str(path)), "evil.fmu", fragment)
        assert repr(member) in err
    no_file_named(Path(member.replace("\\", "/")).name, case.root, Path("/tmp"))


@pytest.mark.parametrize(
    "mode, fragment",
    [
        (stat.S_IFLNK | 0o777, "is a symbolic link"),
        (stat.S_IFCHR | 0o666, "is a character device"),
        (stat.S_IFBLK | 0o666, "is a block device"),
        (stat.S_IFIFO | 0o666, "is a FIFO"),
    ],
    ids=["symlink", "chardev", "blockdev", "fifo"],
)
def test_fmu_special_member_is_refused(case, mode, fragment):
    path = fmu(case.inputs / "evil.fmu", [(special("resources/link", mode), b"/etc/passwd")], md2())
    refused(case.cosim("run", str(path)), "'resources/link'", fragment)


def test_two_model_descriptions_are_ambiguous(case):
    path = case.inputs / "twice.fmu"
    with pytest.warns(UserWarning, match="Duplicate name"):
        fmu(path, [("modelDescription.xml", md2('description="second"'))], md2())
    refused(case.cosim("validate", str(path)), "twice.fmu is ambiguous", "modelDescription.xml")


def test_file_and_folder_of_one_name(case):
    path = fmu(case.inputs / "clash.fmu", [("resources/a", b"x"), ("resources/a/b", b"y")], md2())
    refused(
        case.cosim("validate", str(path)), "clash.fmu is ambiguous", "inside 'resources/a', which is a file"
    )


def test_decompression_bomb_by_ratio(case):
    """100 MiB of zeros in 100 kB: refused from the central directory, nothing unpacked."""
    path = fmu(case.inputs / "bomb.fmu", [("resources/zeros.bin", bytes(100 * 2**20))], md2())
    assert path.stat().st_size < 300_000
    refused(
        case.cosim("run", str(path), name="ratio bomb (100 MiB), cosim run", real=True),
        "'resources/zeros.bin' expands",
        "COSIM_ARCHIVE_MAX_RATIO",
    )


def test_declared_size_bomb_with_default_limits(case):
    """A central directory declaring 3.9 GB for a member of a few bytes (the default limits)."""
    path = fmu(case.inputs / "liar.fmu", [("resources/big.bin", b"0123456789" * 10)], md2())
    data = bytearray(path.read_bytes())
    cd = data.find(b"PK\x01\x02")
    while data[cd + 46 : cd + 46 + 17] != b"resources/big.bin":
        cd = data.find(b"PK\x01\x02", cd + 4)
    data[cd + 24 : cd + 28] = (0xF000_0000).to_bytes(4, "little")  # the uncompressed size
    path.write_bytes(bytes(data))
    refused(case.cosim("run", str(path)), "resources/big.bin", "COSIM_ARCHIVE_")


def test_total_size_limit(case):
    path = fmu(case.inputs / "large.fmu", [("resources/r.bin", os.urandom(3 * 2**20))], md2())
    refused(
        case.cosim("validate", str(path), env={"COSIM_ARCHIVE_MAX_BYTES": "2M"}),
        "large.fmu unpacks to more than 2.0 MiB (COSIM_ARCHIVE_MAX_BYTES)",
    )


def test_member_count_limit(case):
    path = fmu(case.inputs / "many.fmu", [(f"resources/{i}", b"") for i in range(300)], md2())
    refused(
        case.cosim("validate", str(path), env={"COSIM_ARCHIVE_MAX_MEMBERS": "100"}),
        "many.fmu has 301 archive members, more than 100 (COSIM_ARCHIVE_MAX_MEMBERS)",
    )


def test_bad_limit_value(case):
    path = fmu(case.inputs / "ok.fmu", [], md2())
    refused(
        case.cosim("validate", str(path), env={"COSIM_ARCHIVE_MAX_MEMBERS": "lots"}),
        "COSIM_ARCHIVE_MAX_MEMBERS",
    )


# -- SSP archives and references ------------------------------------------------------------------
SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  version="1.0" name="s">
  <ssd:System name="s"><ssd:Elements>
    <ssd:Component name="c" source="{source}"/>
  </ssd:Elements></ssd:System>
</ssd:SystemStructureDescription>
"""


def ssp(path: Path, source: str, members=()) -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", SSD.format(source=source))
        for name, data in members:
            zf.writestr(name, data)
    return path


@pytest.mark.parametrize(
    "source, fragment",
    [
        ("../outside.fmu", "leads outside the SSP's archive"),
        ("resources/../../outside.fmu", "leads outside the SSP's archive"),
        ("ABS", "is an absolute path"),
        ("file://ABS", "is an absolute path"),
        ("https://example.com/x.fmu", "only relative references"),
    ],
    ids=["dotdot", "nested-dotdot", "absolute", "file-uri", "http"],
)
def test_ssp_source_outside_the_archive(case, msd2_fmu, source, fragment):
    outside = case.inputs / "outside.fmu"
    outside.write_bytes(Path(msd2_fmu).read_bytes())
    path = ssp(case.inputs / "sys.ssp", source.replace("ABS", str(outside)))
    refused(case.cosim("validate", str(path)), "sys.ssp", fragment)
    if source.startswith("http"):
        return
    allowed = case.cosim("validate", str(path), "--allow-external")
    assert allowed.returncode == 0, allowed.stderr


def test_ssp_scenario_key_allows_external(case, msd2_fmu):
    (case.inputs / "outside.fmu").write_bytes(Path(msd2_fmu).read_bytes())
    ssp(case.inputs / "sys.ssp", "../outside.fmu")
    yaml_text = "name: s\nssp: sys.ssp\ntime: {start: 0, stop: 0.1, step: 0.01}\ncomponents: {}\n"
    (case.inputs / "s.yaml").write_text(yaml_text)
    refused(case.cosim("validate", "s.yaml"), "leads outside")
    (case.inputs / "s.yaml").write_text(yaml_text + "allow_external: true\n")
    assert case.cosim("validate", "s.yaml").returncode == 0


def test_bare_ssd_confined_to_its_folder(case, msd2_fmu):
    (case.inputs / "outside.fmu").write_bytes(Path(msd2_fmu).read_bytes())
    folder = case.inputs / "system"
    folder.mkdir()
    (folder / "SystemStructure.ssd").write_text(SSD.format(source="../outside.fmu"))
    refused(
        case.cosim("validate", str(folder / "SystemStructure.ssd")),
        "leads outside the SSP's folder of the .ssd",
    )
    (folder / "link.fmu").symlink_to(case.inputs / "outside.fmu")  # a symlink out is outside too
    (folder / "SystemStructure.ssd").write_text(SSD.format(source="link.fmu"))
    refused(case.cosim("validate", str(folder / "SystemStructure.ssd")), "leads outside")


def test_ssp_member_escaping_is_refused(case):
    path = ssp(case.inputs / "sys.ssp", "c.fmu", [("../escape_ssp_x.txt", b"x")])
    refused(case.cosim("validate", str(path)), "sys.ssp", "contains '..'")
    no_file_named("escape_ssp_x.txt", case.root, Path("/tmp"))


def test_ssd_too_large(case):
    big = SSD.format(source="c.fmu").replace("<ssd:System ", "<!--" + " " * (3 * 2**20) + "--><ssd:System ")
    path = case.inputs / "big.ssp"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", big)
    refused(
        case.cosim("validate", str(path), env={"COSIM_XML_MAX_BYTES": "1M"}),
        "SystemStructure.ssd",
        "limited to 1.0 MiB (COSIM_XML_MAX_BYTES)",
    )


# -- 3. bounded parsing -----------------------------------------------------------------------------
def test_huge_attribute_is_linear(case):
    """A 100 MiB attribute in the root element (the version sniffer was quadratic on it)."""
    md = md2('description="' + "a" * (100 * 2**20) + '"')
    path = fmu(case.inputs / "attr.fmu", [], md)
    proc = case.cosim(
        "validate", str(path), env={"COSIM_ARCHIVE_MAX_RATIO": "100000"}, name="100 MiB attribute"
    )
    refused(proc, "attr.fmu")


def test_model_description_too_large(case):
    md = md2().replace("<ModelVariables>", "<!--" + " " * (150 * 2**20) + "--><ModelVariables>")
    path = fmu(case.inputs / "md.fmu", [], md)
    refused(
        case.cosim(
            "validate", str(path), env={"COSIM_ARCHIVE_MAX_RATIO": "100000"}, name="150 MiB description"
        ),
        "md.fmu!modelDescription.xml is 150.0 MiB",
        "128.0 MiB (COSIM_XML_MAX_BYTES)",
    )


def test_a_million_variables(case):
    """10^6 scalar variables (an 8 MB FMU): refused from a count before fmpy parses them."""
    n = 10**6
    rows = b"".join(
        b'<ScalarVariable name="v%d" valueReference="%d" causality="output"><Real/></ScalarVariable>\n'
        % (i, i)
        for i in range(n)
    )
    head, _, tail = md2().encode().partition(b"<ModelVariables>")
    md = (
        head
        + b"<ModelVariables>"
        + rows
        + tail.split(b"</ModelVariables>", 1)[1].replace(b'<Unknown index="1"/>', b"")
    )
    md = md.replace(b"<ModelStructure><Outputs></Outputs></ModelStructure>", b"<ModelStructure/>")
    path = case.inputs / "million.fmu"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        zf.writestr("modelDescription.xml", md)
    refused(
        case.cosim("validate", str(path), name="10^6 variables"),
        "million.fmu declares about 1,000,000 model variables",
        "more than 100,000 (COSIM_MAX_VARIABLES",
    )


MD3_ARRAY = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="a" instantiationToken="{x}">
<CoSimulation modelIdentifier="a"/>
<ModelVariables>
<Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
<Float64 name="big" valueReference="1" causality="output" variability="continuous">
<Dimension start="1000000"/><Dimension start="1000000"/>
</Float64>
</ModelVariables>
<ModelStructure><Output valueReference="1"/></ModelStructure>
</fmiModelDescription>
"""


def test_huge_fmi3_array_names_the_variable(case):
    path = fmu(case.inputs / "array.fmu", [], MD3_ARRAY)
    refused(
        case.cosim("inspect", str(path), name="10^6 x 10^6 array"),
        "array variable 'big' has dimensions 1000000 x 1000000 = 1,000,000,000,000 elements",
        "COSIM_MEMORY_LIMIT",
    )


# -- 4. special files -------------------------------------------------------------------------------
def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


SCENARIO = "name: s\ntime: {{start: 0, stop: 0.1, step: 0.01}}\ncomponents:\n  c: {{{kind}: '{target}'}}\n"


@pytest.mark.parametrize("name", ["pipe.yaml", "pipe", "pipe.fmu", "pipe.ssp", "pipe.ssd", "pipe.xml"])
def test_fifo_as_the_input_file(case, name):
    path = _fifo(case.inputs / name)
    for command in ("validate", "run"):
        refused(case.cosim(command, str(path), real=name == "pipe"), name, "FIFO")


@pytest.mark.parametrize("target", ["/dev/zero", "FIFO", "SOCKET", "FOLDER"])
def test_special_file_as_yaml_fmu(case, target):
    target = _special_target(case, target)
    (case.inputs / "s.yaml").write_text(SCENARIO.format(kind="fmu", target=target))
    err = refused(case.cosim("validate", "s.yaml"), "s.yaml", "is not an FMU file")
    assert any(k in err for k in ("character device", "FIFO", "socket", "folder"))


def _special_target(case, target: str) -> str:
    if target == "FIFO":
        return str(_fifo(case.inputs / "pipe.fmu"))
    if target == "SOCKET":
        sock = socket.socket(socket.AF_UNIX)
        sock.bind(str(case.inputs / "sock.fmu"))
        case.socket = sock  # type: ignore[attr-defined]
        return str(case.inputs / "sock.fmu")
    if target == "FOLDER":
        (case.inputs / "dir.fmu").mkdir()
        return str(case.inputs / "dir.fmu")
    return target


def test_fifo_as_python_file(case):
    _fifo(case.inputs / "block.py")
    (case.inputs / "s.yaml").write_text(SCENARIO.format(kind="python", target="block.py:B"))
    refused(case.cosim("validate", "s.yaml"), "block.py is a FIFO")


@pytest.mark.parametrize("target", ["/dev/zero", "FIFO"])
def test_special_file_as_osp_source(case, target):
    target = _special_target(case, target)
    (case.inputs / "OspSystemStructure.xml").write_text(
        '<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure">'
        f'<Simulators><Simulator name="c" source="{target}"/></Simulators></OspSystemStructure>'
    )
    refused(case.cosim("validate", "OspSystemStructure.xml"), "FMU ", "not a regular file")


@pytest.mark.parametrize("suffix", ["ssp", "fmu", "xml"])
def test_symlink_to_dev_zero(case, suffix):
    link = case.inputs / f"zero.{suffix}"
    link.symlink_to("/dev/zero")
    refused(case.cosim("validate", str(link), name=f"/dev/zero as .{suffix}"), "zero.", "character device")


def test_socket_as_scenario(case):
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(case.inputs / "s.yaml"))
    try:
        refused(case.cosim("validate", "s.yaml"), "s.yaml", "not a regular file")
    finally:
        sock.close()


# -- 5. scenarios are code --------------------------------------------------------------------------
EVIL = """
from pathlib import Path
Path(__file__).with_name("imported_sentinel.txt").write_text("ran")
from cosim.block import Block
class B(Block):
    pass
"""


def test_validate_no_import_runs_no_python(case, msd2_fmu):
    (case.inputs / "evil.py").write_text(EVIL)
    (case.inputs / "m.fmu").write_bytes(Path(msd2_fmu).read_bytes())
    (case.inputs / "s.yaml").write_text(
        "name: s\ntime: {start: 0, stop: 0.1, step: 0.01}\nmetrics: evilmod:metrics\n"
        "components:\n  m: {fmu: m.fmu}\n  b: {python: 'evil.py:B'}\n"
        "connections:\n  - m.x -> b.u\n"
    )
    proc = case.cosim("validate", "s.yaml", "--no-import")
    assert proc.returncode == 0, proc.stderr
    assert "not imported (unchecked): b (evil.py:B), evilmod:metrics" in proc.stdout
    assert not (case.inputs / "imported_sentinel.txt").exists()
    (case.inputs / "s.yaml").write_text((case.inputs / "s.yaml").read_text().replace("m.x", "m.nope"))
    refused(case.cosim("validate", "s.yaml", "--no-import"), "m has no port 'nope'")
    assert not (case.inputs / "imported_sentinel.txt").exists()


def test_worst_cases_are_fast():
    """Printed with -s; each case is also held to TIMEOUT by the harness."""
    for name, seconds in sorted(TIMINGS.items(), key=lambda kv: -kv[1])[:8]:
        print(f"{seconds:6.2f} s  {name}")
    assert all(s < TIMEOUT for s in TIMINGS.values())
