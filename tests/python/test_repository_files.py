"""The standard files at the top of the repository say what the build says:
CITATION.cff and the newest release section of CHANGELOG.md carry the
version of CMakeLists.txt, LICENSE is the MIT licence the citation names."""
import re

from conftest import REPO_ROOT


def cmake_version():
    text = (REPO_ROOT / "CMakeLists.txt").read_text()
    match = re.search(r"^project\(\s*granular_shear\s+VERSION\s+([0-9.]+)", text, re.M)
    assert match, "CMakeLists.txt has no project(granular_shear VERSION ...)"
    return match.group(1)


def test_citation_names_the_build_version_and_the_paper():
    text = (REPO_ROOT / "CITATION.cff").read_text()
    assert re.search(r"^cff-version: 1\.2\.0$", text, re.M)
    versions = re.findall(r"^version: (\S+)$", text, re.M)
    assert versions == [cmake_version()]
    assert re.search(r"^license: MIT$", text, re.M)
    assert "Collective rheology in quasi static shear flow of granular media" in text
    assert re.search(r"family-names: Unger", text)


def test_changelog_newest_release_is_the_build_version():
    headings = re.findall(r"^## (\S+)", (REPO_ROOT / "CHANGELOG.md").read_text(), re.M)
    releases = [h for h in headings if re.fullmatch(r"[0-9]+\.[0-9]+\.[0-9]+", h)]
    assert releases, "CHANGELOG.md has no release section"
    assert releases[0] == cmake_version()
    assert headings[0] in ("Unreleased", cmake_version())


def test_license_is_mit_with_the_authors():
    text = (REPO_ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License")
    assert "Copyright (c) 2026 The granular-shear authors" in text
