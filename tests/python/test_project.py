"""The scripts' shared helpers (scripts/project.py): the names of the recorded ground motions are the
CLI's; generated sections of docs/RESULTS.md replace themselves."""
import subprocess

import project
from project import RECORDS


def test_each_named_record_is_the_file_the_cli_looks_for(cli, tmp_path):
    for name, file in RECORDS.items():
        p = subprocess.run([str(cli), "run", "--record", name, "--motions", str(tmp_path), "--out", "-"],
                           capture_output=True, text=True)
        assert p.returncode == 1, (name, p.stderr)
        assert str(tmp_path / file) in p.stderr, (name, p.stderr)


def test_a_generated_section_replaces_itself_or_goes_before_reproduce():
    """docs/RESULTS.md's sections written by their own scripts (§7 drive_iteration.py, §8
    reproduce_paper.py): in place when present, else before "## Reproduce", the rest kept."""
    page = "# R\n\n## 1. A\n\na\n\n## Reproduce\n\nrun\n"
    seven = project.replace_section(page, "## 7. S", "## 7. S\n\nfirst\n")
    assert seven == "# R\n\n## 1. A\n\na\n\n## 7. S\n\nfirst\n\n## Reproduce\n\nrun\n"
    eight = project.replace_section(seven, "## 8. T", "## 8. T\n\nt\n")
    assert eight.index("## 7. S") < eight.index("## 8. T") < eight.index("## Reproduce")
    again = project.replace_section(eight, "## 7. S", "## 7. S\n\nsecond\n")
    assert again == eight.replace("first", "second")
