"""The batch manifest (docs/batch.md) and the plan made from it: one task per input, operation
and character, each with its output path and a content key for resume."""

from __future__ import annotations

import glob
import hashlib
import json
import os
import pathlib
from dataclasses import dataclass, field

OPERATIONS = ("convert", "reduce", "retarget", "bake", "weights", "info", "motion_db")
# Default output naming per operation; fields: {op} {stem} {name} {ext} {character} {index}.
NAMES = {
    "convert": "{op}/{stem}.{ext}",
    "reduce": "{op}/{stem}.{ext}",
    "retarget": "{op}/{character}/{stem}.{ext}",
    "bake": "{op}/{stem}.{ext}",
    "weights": "{op}/{stem}.{ext}",
    "motion_db": "{op}.{ext}",
}
DEFAULT_EXT = {"convert": "glb", "reduce": "glb", "retarget": "glb", "bake": "glb", "weights": "glb",
               "motion_db": "rkm"}
# Keys of an operation entry that the batch layer reads; the rest are rigkit's options.
BATCH_KEYS = {"op", "to", "name", "onto"}
TOP_KEYS = {"inputs", "out", "results", "options", "operations", "retries", "workers", "cluster"}


class ManifestError(ValueError):
    """A manifest that cannot be run: the message is ``FILE: ELEMENT: problem``."""


@dataclass
class Task:
    """One unit of work: what a worker runs (plain data, picklable)."""

    index: int
    input: str
    operation: str
    output: str | None
    options: str  # JSON object text, keys sorted
    character: str = ""
    key: str = ""
    attempts: int = 0
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {
            "index": self.index,
            "input": self.input,
            "operation": self.operation,
            "output": self.output,
            "options": self.options,
            "character": self.character,
            "key": self.key,
        }


@dataclass
class Plan:
    """The tasks of a manifest and where its results go."""

    tasks: list[Task]
    out: pathlib.Path
    results: pathlib.Path
    retries: int = 2
    inputs: list[str] = field(default_factory=list)


def is_url(s: str) -> bool:
    return "://" in s and not s.startswith("file://")


def _local(path: str) -> str:
    """A ``file://`` URL as the local path it names; anything else as it is."""
    return path[len("file://"):] if path.startswith("file://") else path


def _fsspec():
    try:
        import fsspec
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ManifestError("inputs: a URL input needs fsspec (pip install fsspec and the filesystem's package)") from e
    return fsspec


class UrlFolder(str):
    """An output folder given as an fsspec URL: ``/`` joins like a path, ``resolve`` is itself."""

    def __truediv__(self, rel):
        return UrlFolder(self.rstrip("/") + "/" + str(rel).lstrip("/"))

    def resolve(self):
        return self


def exists(path: str) -> bool:
    """A local path or fsspec URL exists."""
    if is_url(path):
        fs, p = _fsspec().core.url_to_fs(path)
        return fs.exists(p)
    return os.path.exists(path)


def read_bytes(path: str) -> bytes:
    if path.startswith("file://"):
        path = path[len("file://"):]
    if is_url(path):
        with _fsspec().open(path, "rb") as f:
            return f.read()
    with open(path, "rb") as f:
        return f.read()


def load_manifest(path) -> dict:
    """A manifest file (.json, or .toml on Python 3.11+) as a dict, with ``_base`` its folder."""
    p = pathlib.Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise ManifestError(f"{p}: {e.strerror or e}") from e
    if p.suffix.lower() == ".toml":
        try:
            import tomllib
        except ImportError:  # Python < 3.11
            try:
                import tomli as tomllib
            except ImportError as e:
                raise ManifestError(f"{p}: file name: TOML needs Python 3.11+ or tomli; or write JSON") from e
        try:
            m = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ManifestError(f"{p}: TOML: {e}") from e
    elif p.suffix.lower() == ".json":
        try:
            m = json.loads(text)
        except json.JSONDecodeError as e:
            raise ManifestError(f"{p}: JSON: {e}") from e
    else:
        raise ManifestError(f"{p}: file name: a manifest ends in .json or .toml")
    if not isinstance(m, dict):
        raise ManifestError(f"{p}: manifest: must be an object")
    m["_base"] = str(p.parent.resolve())
    m["_file"] = str(p)
    return m


def _expand(pattern: str, base: str, where: str) -> list[str]:
    if pattern.startswith("file://"):
        pattern = pattern[len("file://"):]
    if is_url(pattern):
        fs, _, paths = _fsspec().get_fs_token_paths(pattern)
        proto = pattern.split("://", 1)[0]
        found = sorted(p if "://" in p else f"{proto}://{p}" for p in paths)
    else:
        full = pattern if os.path.isabs(pattern) else os.path.join(base, pattern)
        if glob.has_magic(full):
            found = sorted(p for p in glob.glob(full, recursive=True) if os.path.isfile(p))
        else:
            found = [full] if os.path.exists(full) else []
            if not found:
                raise ManifestError(f"{where}: '{pattern}': no such file")
    if not found:
        raise ManifestError(f"{where}: '{pattern}' matches no file")
    return [f if is_url(f) else os.path.abspath(f) for f in found]


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def plan(manifest: dict, *, out=None, results=None, check=None) -> Plan:
    """Expands a manifest into tasks; refuses (ManifestError) before any work when something is
    wrong: unknown keys, options rigkit does not accept, inputs that match nothing, two tasks
    writing the same output."""
    where = manifest.get("_file", "manifest")
    base = manifest.get("_base", os.getcwd())
    unknown = set(k for k in manifest if not k.startswith("_")) - TOP_KEYS
    if unknown:
        raise ManifestError(f"{where}: key '{sorted(unknown)[0]}': unknown (known: {', '.join(sorted(TOP_KEYS))})")
    inputs = manifest.get("inputs")
    if isinstance(inputs, str):
        inputs = [inputs]
    if not inputs or not all(isinstance(i, str) for i in inputs):
        raise ManifestError(f"{where}: inputs: a non-empty list of paths, globs or URLs is required")
    files: list[str] = []
    for pattern in inputs:
        for f in _expand(pattern, base, f"{where}: inputs"):
            if f not in files:
                files.append(f)
    out_dir = out or manifest.get("out")
    if not out_dir:
        raise ManifestError(f"{where}: out: the output folder is required")
    out_dir = _local(str(out_dir))
    if is_url(str(out_dir)):  # an fsspec URL: outputs are uploaded whole once written (task.py)
        out_dir = UrlFolder(str(out_dir))
        if not (results or manifest.get("results")):
            raise ManifestError(f"{where}: results: a local path for the results table is required when out is a URL")
    else:
        out_dir = pathlib.Path(out_dir if os.path.isabs(str(out_dir)) else os.path.join(base, str(out_dir))).resolve()
    res = _local(str(results or manifest.get("results") or (out_dir / "results.csv")))
    res = pathlib.Path(res if os.path.isabs(str(res)) else os.path.join(base, str(res))).resolve()
    if res.suffix.lower() != ".csv":
        raise ManifestError(f"{res}: file name: the results table ends in .csv (a .parquet is written beside it)")
    common = manifest.get("options", {})
    if not isinstance(common, dict):
        raise ManifestError(f"{where}: options: must be an object")
    ops = manifest.get("operations")
    if not ops or not isinstance(ops, list):
        raise ManifestError(f"{where}: operations: a non-empty list is required")
    retries = manifest.get("retries", 2)
    if not isinstance(retries, int) or retries < 0:
        raise ManifestError(f"{where}: retries: must be a whole number >= 0")
    if check is None:
        from .._rigkit import batch_check as check
    version = _version()
    input_digest = {f: _digest(read_bytes(f)) for f in files}
    stems: dict[str, str] = {}
    for f in files:
        stem = pathlib.PurePosixPath(f).stem
        if stem in stems:
            raise ManifestError(f"{where}: inputs: '{f}' and '{stems[stem]}' have the same name '{stem}'; outputs would collide")
        stems[stem] = f
    tasks: list[Task] = []
    outputs: dict[str, str] = {}
    for k, entry in enumerate(ops):
        at = f"{where}: operations[{k}]"
        if isinstance(entry, str):
            entry = {"op": entry}
        if not isinstance(entry, dict) or entry.get("op") not in OPERATIONS:
            raise ManifestError(f"{at}: op: must be one of {', '.join(OPERATIONS)}")
        op = entry["op"]
        options = dict(common)
        options.update({key: v for key, v in entry.items() if key not in BATCH_KEYS})
        if op == "info":
            ext = None
        else:
            ext = str(entry.get("to", DEFAULT_EXT[op])).lower().lstrip(".")
        template = entry.get("name", NAMES.get(op, ""))
        characters: list[tuple[str, str]] = [("", "")]
        if op == "retarget":
            onto = entry.get("onto")
            if isinstance(onto, str):
                onto = [onto]
            if not onto:
                raise ManifestError(f"{at}: onto: retarget needs one or more character files")
            characters = []
            for c in onto:
                for path in _expand(c, base, f"{at}: onto"):
                    characters.append((pathlib.PurePosixPath(path).stem, path))
        elif "onto" in entry:
            raise ManifestError(f"{at}: onto: only retarget takes characters")
        if op == "motion_db":
            # One task over every input: one database from the whole set.
            urls = [f for f in files if is_url(f)]
            if urls:
                raise ManifestError(f"{at}: inputs: motion_db reads local files only ('{urls[0]}')")
            opts = dict(options, inputs=list(files))
            text = json.dumps(opts, sort_keys=True)
            try:
                check(op, text, f"{op}.{ext}")
            except ValueError as e:
                raise ManifestError(f"{at}: {e}") from e
            try:
                rel = template.format(op=op, stem=op, name=op, ext=ext, character="", index=len(tasks))
            except (KeyError, IndexError, ValueError) as e:
                raise ManifestError(f"{at}: name: '{template}': {e}") from e
            output = str((out_dir / rel).resolve())
            if output in outputs:
                raise ManifestError(f"{at}: name: '{output}' would be written by two tasks")
            outputs[output] = files[0]
            keyed = dict(options)
            key = _digest(json.dumps([version, op, keyed, [input_digest[f] for f in files], "", ext]).encode())
            tasks.append(Task(len(tasks), files[0], op, output, text, "", key))
            continue
        for cname, cpath in characters:
            opts = dict(options)
            cdigest = ""
            if cpath:
                opts["onto"] = cpath
                cdigest = _digest(read_bytes(cpath))
            text = json.dumps(opts, sort_keys=True)
            try:
                if ext is None:
                    check(op, text)
                else:  # the output's extension too, before any work
                    check(op, text, f"{op}.{ext}")
            except ValueError as e:
                raise ManifestError(f"{at}: {e}") from e
            # The key: what the output depends on (option values but not the character's path).
            keyed = dict(opts)
            keyed.pop("onto", None)
            for f in files:
                stem = pathlib.PurePosixPath(f).stem
                output = None
                if ext is not None:
                    try:
                        rel = template.format(op=op, stem=stem, name=pathlib.PurePosixPath(f).name,
                                              ext=ext, character=cname, index=len(tasks))
                    except (KeyError, IndexError, ValueError) as e:
                        raise ManifestError(f"{at}: name: '{template}': {e}") from e
                    output = str((out_dir / rel).resolve())
                    if output in outputs:
                        raise ManifestError(f"{at}: name: '{output}' would be written by two tasks ({outputs[output]} and {f}); put {{stem}} or {{character}} in the name")
                    outputs[output] = f
                key = _digest(json.dumps([version, op, keyed, input_digest[f], cdigest, ext]).encode())
                tasks.append(Task(len(tasks), f, op, output, text, cname, key))
    return Plan(tasks, out_dir, res, retries, files)


def convert_plan(inputs, *, to: str, out, scale=None, results=None, base=None) -> dict:
    """The manifest of ``rigkit batch convert``: every input converted to ``to`` in ``out``."""
    m = {"inputs": list(inputs), "out": str(out), "operations": [{"op": "convert", "to": to}]}
    if to not in ("glb", "gltf", "bvh", "usda"):
        raise ManifestError(f"--to: '{to}' is not glb, gltf, bvh or usda")
    m["operations"][0]["name"] = "{stem}.{ext}"
    if scale is not None:
        m["options"] = {"bvh_scale": scale}
    if results:
        m["results"] = str(results)
    m["_base"] = base or os.getcwd()
    m["_file"] = "rigkit batch convert"
    return m


_CODE: list[str] = []


def _version() -> str:
    """The package version and a digest of the native module: new code, new keys."""
    if not _CODE:
        from .. import _rigkit

        try:
            from importlib.metadata import version

            v = version("rigkit")
        except Exception:  # pragma: no cover - not installed as a distribution
            v = "unknown"
        with open(_rigkit.__file__, "rb") as f:
            _CODE.append(f"{v}:{_digest(f.read())}")
    return _CODE[0]
