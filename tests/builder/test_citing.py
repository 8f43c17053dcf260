"""The repository URL as a build setting and the citation files the build fills in (book/builder/citing.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book"))

from builder import citing  # noqa: E402


def test_remote_url_makes_a_browsable_address_or_none():
    assert citing.remote_url("git@github.com:owner/cranelib.git\n") == "https://github.com/owner/cranelib"
    assert citing.remote_url("ssh://git@gitlab.com/g/sub/cranelib.git") == "https://gitlab.com/g/sub/cranelib"
    assert citing.remote_url("https://github.com/owner/cranelib.git") == "https://github.com/owner/cranelib"
    assert citing.remote_url("https://user:token@github.com/o/r") == "https://github.com/o/r"   # no credentials
    assert citing.remote_url("/work/main") == "" and citing.remote_url("") == ""


def _repo(tmp_path, url_in_config="", remote=None):
    (tmp_path / "_config.yml").write_text(yaml.safe_dump({"repository": {"url": url_in_config}}))
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    if remote:
        subprocess.run(["git", "-C", str(tmp_path), "remote", "add", "origin", remote], check=True)
    return tmp_path / "_config.yml"


def test_resolve_repository_parameter_then_config_then_remote(tmp_path):
    cfg = _repo(tmp_path, "", "git@github.com:o/r.git")
    assert citing.resolve_repository(cfg, tmp_path, env={}) == ("https://github.com/o/r", "the git remote origin")
    cfg.write_text(yaml.safe_dump({"repository": {"url": "https://example.org/c"}}))
    assert citing.resolve_repository(cfg, tmp_path, env={}) == ("https://example.org/c", "_config.yml")
    got = citing.resolve_repository(cfg, tmp_path, env={citing.ENV: " https://x.org/y "})
    assert got == ("https://x.org/y", f"the build parameter ${citing.ENV}")


def test_resolve_repository_none_set(tmp_path):
    cfg = _repo(tmp_path, "", "/some/local/path")
    assert citing.resolve_repository(cfg, tmp_path, env={}) == ("", "")


def test_bibtex_is_a_misc_entry_with_howpublished_url_and_the_commit():
    names = citing.authors(ROOT / "CITATION.cff")
    b = citing.bibtex_entry("k", names, "A title", 2026, "0.1.0", "https://example.org/c", "0123456789ab")
    assert b.startswith("@misc{k,\n") and b.endswith("\n}") and "@software" not in b
    assert "howpublished = {\\url{https://example.org/c}}" in b and "url          = {https://example.org/c}" in b
    assert "note         = {Version 0.1.0, commit 0123456789ab}" in b
    assert "author       = {{cranelib contributors}}" in b      # an entity, braced
    two = citing.bibtex_entry("k", [{"family-names": "Doe", "given-names": "Jane"}, {"name": "Lab"}], "T", 2026,
                              "1", "", "abc")
    assert "author       = {Doe, Jane and {Lab}}" in two and "url " not in two
    assert "howpublished = {Executable Jupyter Book and Python library}" in two
    assert b.count("{") == b.count("}")


def test_write_citing_fills_the_page_the_cff_copy_and_the_footer_and_says_once(tmp_path):
    root = tmp_path / "repo"
    root.mkdir()
    _repo(root, "")
    (root / "CITATION.cff").write_text((ROOT / "CITATION.cff").read_text())
    src = tmp_path / "src"
    (src / "book").mkdir(parents=True)
    (src / "book" / "cite.md").write_text((ROOT / "book" / "cite.md").read_text())
    (src / "_config.yml").write_text((ROOT / "_config.yml").read_text())
    said = []
    assert citing.write_citing(src, root, "f" * 40, say=said.append, env={}) == ""
    assert len(said) == 1 and "no repository URL is set" in said[0] and "repository.url" in said[0]
    page = (src / "book" / "cite.md").read_text()
    import re

    assert not re.search(r"\{\{[a-z]+\}\}", page) and "names no repository URL" in page and "ffffffffffff" in page
    assert "cranelib contributors (2026)" in page and "@misc{cranelib2026," in page
    cff = yaml.safe_load((src / "book" / "downloads" / "CITATION.cff").read_text())
    assert cff["commit"] == "f" * 40 and "repository-code" not in cff
    said.clear()
    assert citing.write_citing(src, root, "abc", say=said.append, env={citing.ENV: "https://e.org/c"}) == "https://e.org/c"
    assert not said
    cfg = yaml.safe_load((src / "_config.yml").read_text())
    assert cfg["sphinx"]["config"]["html_context"]["cranelib_repository"] == "https://e.org/c"
    cff = yaml.safe_load((src / "book" / "downloads" / "CITATION.cff").read_text())
    assert cff["repository-code"] == "https://e.org/c"


def test_footer_uses_the_build_url_or_says_how_to_set_it():
    text = (ROOT / "book" / "_templates" / "extra-footer.html").read_text()
    assert "{% if cranelib_repository %}" in text and "pathto('book/get_code')" in text


def test_execution_page_timings_note_and_checksums(tmp_path):
    from builder import pages

    assert pages.timings_note(0, 15) == "Timings quoted in the chapters were measured on this machine, in this build."
    assert "reused every chapter" in pages.timings_note(15, 15) and "not in this build" in pages.timings_note(15, 15)
    assert "reused 3 of the 15 chapters" in pages.timings_note(3, 15)
    f = tmp_path / "a.txt"
    f.write_bytes(b"abc")
    assert pages.checksum_rows([f, tmp_path / "missing"]) == [
        ("a.txt", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad")]


def test_published_build_record_names_no_folder_of_the_build_machine(tmp_path):
    import json

    from builder import downloads as dl

    art = tmp_path / "out" / "_build" / "artifacts"
    art.mkdir(parents=True)
    rec = {"profile_file": "/home/u/repo/book/profiles/quick.yaml", "chapters": {"05_training": {
        "artifacts_dir": str(art), "surrogate_path": str(art / "surrogate.npz"), "n": 3, "crane": {}}}}
    (art / "build.json").write_text(json.dumps(rec))
    dest = tmp_path / "dest"
    got = dl.write_downloads(art, dest, samples=set())
    pub = json.loads((dest / "build.json").read_text())
    assert pub["chapters"]["05_training"]["artifacts_dir"] == "_build/artifacts"
    assert pub["chapters"]["05_training"]["surrogate_path"] == "_build/artifacts/surrogate.npz"
    assert pub["profile_file"] == "quick.yaml" and pub["chapters"]["05_training"]["n"] == 3
    assert str(tmp_path) not in (dest / "build.json").read_text()
    assert [d.name for d in got] == ["build.json"] and got[0].size == (dest / "build.json").stat().st_size
