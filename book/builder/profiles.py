"""The values each chapter gets: a named profile (the pipeline sizes of
``cranelib.studies.reproduce.PROFILES`` overlaid with ``book/profiles/<name>.yaml``) or a YAML file, with a
``--params`` overlay, each checked against the chapter parameters' specs before anything runs."""

from __future__ import annotations

from pathlib import Path

import yaml

from cranelib.book.params import ParameterError, check_values, validate
from cranelib.studies.reproduce import PROFILES as RUN_PROFILES

from .errors import BuildError
from .sources import PROFILES

#: Parameters the builder sets itself (a profile may not).
BUILDER_SET = ("artifacts_dir", "surrogate_path", "results_path", "profile")


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key given twice in one mapping (plain YAML keeps the last value)."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice (lines {seen[key] + 1} and {key_node.start_mark.line + 1}); "
                    "give each parameter once", key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


def load_yaml(path: Path, what: str) -> dict:
    if not path.is_file():
        raise BuildError(f"{what} file not found: {path}")
    try:
        data = yaml.load(path.read_text(), Loader=_UniqueKeyLoader) or {}
    except yaml.YAMLError as exc:
        raise BuildError(f"{what} file {path} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise BuildError(f"{what} file {path} must hold a mapping of parameter names to values")
    return data


def profile_path(profile: str) -> Path:
    p = Path(profile)
    if p.suffix in (".yaml", ".yml") or p.is_file():
        return p.resolve()
    path = PROFILES / f"{profile}.yaml"
    if not path.is_file():
        names = sorted(q.stem for q in PROFILES.glob("*.yaml"))
        raise BuildError(f"unknown profile {profile!r}; available: {', '.join(names)} (or give a path to a YAML file)")
    return path


def chapter_parameters(chapters: dict[str, dict], layers: list[tuple[str, dict]]) -> dict[str, dict]:
    """Resolve the values each chapter gets from the profile and overlay layers.

    ``chapters``: ``{stem: declared defaults}``; ``layers``: ``[(label, mapping), ...]`` applied in order.
    Raises BuildError naming the file and key for unknown keys and bad values.
    """
    declared_any = {k for d in chapters.values() for k in d}
    out = {stem: {} for stem in chapters}
    for label, data in layers:
        for key, value in data.items():
            if key in chapters:  # a per-chapter section
                if not isinstance(value, dict):
                    raise BuildError(f"{label}: section {key!r} must be a mapping of parameter names to values")
                for k, v in value.items():
                    if k not in chapters[key]:
                        raise BuildError(f"{label}: chapter {key} has no parameter {k!r}; it accepts: "
                                         f"{', '.join(sorted(set(chapters[key]) - set(BUILDER_SET)))}")
                    out[key][k] = _checked(label, f"{key}.{k}", k, v)
                continue
            if key in BUILDER_SET:
                raise BuildError(f"{label}: {key!r} is set by the builder and cannot be given in a profile")
            if key not in declared_any:
                import difflib

                near = difflib.get_close_matches(key, sorted(declared_any | set(chapters)), n=1)
                hint = f" (did you mean {near[0]!r}?)" if near else ""
                raise BuildError(f"{label}: unknown parameter {key!r}{hint}; no chapter declares it. Known: "
                                 f"{', '.join(sorted(declared_any - set(BUILDER_SET)))}")
            v = _checked(label, key, key, value)
            for stem, decl in chapters.items():
                if key in decl:
                    out[stem][key] = v
    for stem, values in out.items():  # values checked together: the crane block with the chapter's dt
        try:
            check_values({**chapters[stem], **values})
        except ParameterError as exc:
            raise BuildError(f"{layers[-1][0]}: chapter {stem}: {exc}") from None
    return out


def resolve_profile(profile: str, declared: dict[str, dict], params_file: str | None = None):
    """``(profile path, {chapter: parameters})``: the values each chapter gets from ``profile`` (the pipeline sizes
    of ``cranelib.studies.reproduce.PROFILES`` overlaid with ``book/profiles/<name>.yaml``) and ``params_file``;
    ``declared``: ``{chapter: declared defaults}`` (:func:`declared_parameters`)."""
    ppath = profile_path(profile)
    layers = []
    if ppath.parent == PROFILES and ppath.stem in RUN_PROFILES:  # the pipeline sizes: one source
        declared_any = {k for d in declared.values() for k in d}
        layers.append((f"cranelib.studies.reproduce.PROFILES[{ppath.stem!r}]",
                       {k: v for k, v in RUN_PROFILES[ppath.stem].items() if k in declared_any}))
    layers.append((f"profile {ppath.name}", load_yaml(ppath, "profile")))
    if params_file:
        layers.append((f"params {params_file}", load_yaml(Path(params_file), "params")))
    return ppath, chapter_parameters(declared, layers)


def _checked(label, where, name, value):
    try:
        return validate(name, value)
    except ParameterError as exc:
        raise BuildError(f"{label}: {where}: {exc}") from None


def builder_values(declared: dict[str, dict], per_name: dict[str, dict], chapters: list[str], artifacts: Path,
                   profile: str) -> dict[str, dict]:
    """``{chapter: parameters}``: each chapter's profile values with those of :data:`BUILDER_SET` it declares
    (the artifacts folder, chapter 5's surrogate and results, the profile's name)."""
    auto = {"artifacts_dir": str(artifacts), "surrogate_path": str(artifacts / "surrogate.npz"),
            "results_path": str(artifacts / "results.json"), "profile": profile}
    out = {}
    for c in chapters:
        name = Path(c).name
        out[c] = {**per_name[name], **{k: v for k, v in auto.items() if k in declared[name]}}
    return out
