"""Builds coevo_client with the Python modules of the coevo protos generated inside it.

At build time (pip install, pip wheel, an editable install) the protos of proto/coevo/v1 are
compiled into the subpackage coevo_client.v1: `*_pb2.py` and their `.pyi` type stubs, and
`service_pb2_grpc.py`. Their imports are made relative, so the package needs no top-level
`coevo` module and imports from any directory.

The compiler, in this order:
  1. $PROTOC and $GRPC_PYTHON_PLUGIN, when both are set;
  2. `protoc` and `grpc_python_plugin` on PATH (Debian 12: protobuf-compiler, protobuf-compiler-grpc);
  3. the module grpc_tools.protoc of grpcio-tools (a recent one: Debian 12's python3-grpc-tools
     1.14 bundles a protoc that predates proto3 `optional` and cannot compile these protos).
The protos are taken from $COEVO_PROTO_DIR, else ./proto, else ../../proto (the repository's);
the version from the `project(coevo VERSION ...)` line of the repository's CMakeLists.txt.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
PACKAGE = "coevo_client"
GENERATED = "v1"  # coevo_client.v1: the proto package coevo.v1


def proto_root():
    """The directory holding coevo/v1/*.proto."""
    candidates = [os.environ.get("COEVO_PROTO_DIR"), HERE / "proto", HERE.parent.parent / "proto"]
    for candidate in candidates:
        if candidate and (Path(candidate) / "coevo" / "v1" / "service.proto").is_file():
            return Path(candidate).resolve()
    raise SystemExit("coevo_client: no coevo/v1/service.proto in $COEVO_PROTO_DIR, ./proto or ../../proto; "
                     "build from the coevo repository (pip install ./clients/python) or set COEVO_PROTO_DIR")


def version():
    for cmake in (HERE.parent.parent / "CMakeLists.txt", proto_root().parent / "CMakeLists.txt"):
        if cmake.is_file():
            m = re.search(r"project\(\s*coevo\s+VERSION\s+([0-9][0-9.]*)", cmake.read_text())
            if m:
                return m.group(1)
    pkg_info = HERE / "PKG-INFO"  # an sdist
    if pkg_info.is_file():
        m = re.search(r"^Version: (.+)$", pkg_info.read_text(), re.M)
        if m:
            return m.group(1).strip()
    raise SystemExit("coevo_client: no `project(coevo VERSION ...)` in the repository's CMakeLists.txt")


def protoc_command():
    """The compiler as a command prefix; its grpc_python plugin included."""
    protoc, plugin = os.environ.get("PROTOC"), os.environ.get("GRPC_PYTHON_PLUGIN")
    if not (protoc and plugin):
        protoc, plugin = shutil.which("protoc"), shutil.which("grpc_python_plugin")
    if protoc and plugin:
        return [protoc, f"--plugin=protoc-gen-grpc_python={plugin}"]
    try:
        import grpc_tools  # noqa: F401
    except ImportError:
        raise SystemExit("coevo_client: no protoc with grpc_python_plugin found (Debian 12: apt-get install "
                         "protobuf-compiler protobuf-compiler-grpc; or set PROTOC and GRPC_PYTHON_PLUGIN), "
                         "and no grpcio-tools") from None
    return [sys.executable, "-m", "grpc_tools.protoc"]


_ABSOLUTE = re.compile(r"^from coevo\.v1 import ", re.M)


def generate(target):
    """Writes coevo_client/v1 under `target` (a build_lib or the source tree)."""
    root = proto_root()
    protos = sorted((root / "coevo" / "v1").glob("*.proto"))
    services = [p for p in protos if re.search(r"^service\s", p.read_text(), re.M)]
    out = Path(target) / PACKAGE / GENERATED
    with tempfile.TemporaryDirectory() as tmp:
        base = protoc_command() + [f"-I{root}"]
        for extra, files in ((["--python_out", tmp, "--pyi_out", tmp], protos), (["--grpc_python_out", tmp], services)):
            command = base + extra + [str(p) for p in files]
            done = subprocess.run(command, capture_output=True, text=True)
            if done.returncode != 0:
                raise SystemExit(f"coevo_client: {' '.join(command)} failed:\n{done.stderr}")
        if out.exists():
            shutil.rmtree(out)
        out.mkdir(parents=True)
        for path in sorted((Path(tmp) / "coevo" / "v1").iterdir()):
            text = _ABSOLUTE.sub("from . import ", path.read_text())
            (out / path.name).write_text(text)
    (out / "__init__.py").write_text(
        '"""The Python modules of the protos of coevo.v1, generated when this package was built."""\n')


class BuildPy(build_py):
    def run(self):
        editable = getattr(self, "editable_mode", False)
        if not editable:  # nothing left over from an earlier build of another version of the sources
            shutil.rmtree(Path(self.build_lib) / PACKAGE, ignore_errors=True)
        super().run()
        generate(HERE if editable else self.build_lib)


setup(version=version(), cmdclass={"build_py": BuildPy})
