//! The documentation a user gets: `docs/INTERFACE.md` is the one generated from the variable
//! table (like the golden interface file, it fails when the committed file is out of date), and
//! the README, `docs/*.md`, the FMU's `modelDescription.xml`, `documentation/` and the strings
//! of its binary name no local folder a user's clone or a downloaded FMU does not have, and link only to what exists.
//!
//! Regenerate `docs/INTERFACE.md` with `DLST_UPDATE_GOLDEN=1 cargo test --release -p dlst-fmu
//! --test documentation`.

use dlst_fmu::documentation::{files, interface_markdown};
use dlst_fmu::{model_description_xml, workspace_root, Baked};
use std::path::{Path, PathBuf};

include!("../../tests/common/user_text.rs");

#[test]
fn interface_md_is_generated_from_the_variable_table() {
    let path = workspace_root().join("docs/INTERFACE.md");
    let now = interface_markdown();
    if std::env::var_os("DLST_UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, &now).unwrap();
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    let stale: Vec<String> = {
        let (c, n): (Vec<&str>, Vec<&str>) = (committed.lines().collect(), now.lines().collect());
        let removed = c.iter().filter(|l| !n.contains(l)).map(|l| format!("- {l}"));
        let added = n.iter().filter(|l| !c.contains(l)).map(|l| format!("+ {l}"));
        removed.chain(added).collect()
    };
    assert!(
        committed == now,
        "docs/INTERFACE.md is out of date (regenerate with DLST_UPDATE_GOLDEN=1 cargo test --release -p dlst-fmu \
         --test documentation):\n{}",
        stale.join("\n")
    );
}

/// The relative link targets of Markdown `text`: `[…](target)` and `![…](target)`, outside code
/// blocks, without `#fragment` and title; web addresses and in-page anchors are left out.
fn markdown_links(text: &str) -> Vec<String> {
    let mut links = Vec::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        for (i, _) in line.match_indices("](") {
            let rest = &line[i + 2..];
            let Some(end) = rest.find(')') else { continue };
            let target = rest[..end].split_whitespace().next().unwrap_or("");
            let target = target.split('#').next().unwrap_or("");
            let external = ["http://", "https://", "mailto:"].iter().any(|p| target.starts_with(p));
            if !target.is_empty() && !external {
                links.push(target.to_string());
            }
        }
    }
    links
}

/// Lines (1-based) of table rows in Markdown `text` with an unescaped `|` inside a code span:
/// GitHub ends the cell there, even inside backticks, and the row falls apart.
fn broken_table_rows(text: &str) -> Vec<usize> {
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if !line.trim_start().starts_with('|') {
            continue;
        }
        if line.split('`').skip(1).step_by(2).any(|code| code.replace("\\|", "").contains('|')) {
            rows.push(n + 1);
        }
    }
    rows
}

/// The user-facing Markdown files: the README and `docs/*.md`.
fn markdown_files() -> Vec<PathBuf> {
    let root = workspace_root();
    let mut files = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

#[test]
fn readme_and_docs_name_no_local_folders_and_their_links_resolve() {
    let root = workspace_root();
    let mut problems = Vec::new();
    for file in markdown_files() {
        let shown = file.strip_prefix(&root).unwrap_or(&file).display().to_string();
        let text = std::fs::read_to_string(&file).unwrap();
        problems.extend(local_reference_problems(&shown, &text));
        for n in broken_table_rows(&text) {
            problems.push(format!("{shown}:{n}: a `|` inside a code span of a table row (write \\|)"));
        }
        let dir = file.parent().unwrap_or(Path::new("."));
        for target in markdown_links(&text) {
            if !dir.join(&target).exists() {
                problems.push(format!("{shown}: link to {target}, which does not exist"));
            }
        }
    }
    assert!(problems.is_empty(), "user-facing Markdown:\n{}", problems.join("\n"));
}

#[test]
fn the_fmu_documentation_names_no_local_folders_and_its_links_resolve() {
    let xml = model_description_xml(None, &Baked::default()).unwrap();
    let mut problems = local_reference_problems("modelDescription.xml", &xml);
    let docs = files(None, &Baked::default());
    let names: Vec<&str> = docs.iter().map(|(n, _)| n.as_str()).collect();
    for (name, bytes) in &docs {
        let Ok(text) = std::str::from_utf8(bytes) else { continue };
        problems.extend(local_reference_problems(name, text));
        for attribute in ["src=\"", "href=\""] {
            for (i, _) in text.match_indices(attribute) {
                let rest = &text[i + attribute.len()..];
                let target = &rest[..rest.find('"').unwrap_or(rest.len())];
                let external = ["http://", "https://", "#"].iter().any(|p| target.starts_with(p));
                if !external && !names.contains(&target) {
                    problems.push(format!("documentation/{name}: link to {target}, which the FMU does not have"));
                }
            }
        }
    }
    assert!(names.contains(&"index.html"), "{names:?}");
    assert!(problems.is_empty(), "the FMU's documentation:\n{}", problems.join("\n"));
}

/// The messages compiled into `DLST.so` (errors, warnings, descriptions) are user-facing too:
/// every run of printable characters in the binary is checked like the documentation.
#[test]
fn the_fmu_binary_s_strings_name_no_local_folders() {
    let library = dlst_fmu::build_cdylib().expect("build the FMU binary");
    let bytes = std::fs::read(&library).unwrap_or_else(|e| panic!("{}: {e}", library.display()));
    let strings: Vec<String> = bytes
        .split(|b| !(b.is_ascii_graphic() || *b == b' '))
        .filter(|run| run.len() >= 6)
        .map(|run| String::from_utf8_lossy(run).into_owned())
        .collect();
    assert!(strings.iter().any(|s| s.contains("docs/MODEL.md")), "no message cites docs/MODEL.md");
    let problems: Vec<String> = strings.iter().flat_map(|s| local_reference_problems("DLST.so", s)).collect();
    assert!(problems.is_empty(), "strings of DLST.so:\n{}", problems.join("\n"));
}

#[test]
fn the_link_and_path_checks_catch_what_they_should() {
    let md = "see [MODEL](docs/MODEL.md#sec) and ![x](figures/a.png \"t\"), [web](https://x.org), [a](#b)\n\
              ```\n[code](not/a/link)\n```\n";
    assert_eq!(markdown_links(md), ["docs/MODEL.md", "figures/a.png"]);
    assert!(local_reference_problems("t", "see docs/MODEL.md §3, [MODEL.md](MODEL.md)").is_empty());
    assert_eq!(local_reference_problems("t", "see MODEL.md §3").len(), 1);
    assert_eq!(local_reference_problems("t", "the split (MODEL.md §4)").len(), 1);
    assert_eq!(local_reference_problems("t", "records in ../shared/ground_motions").len(), 1);
    assert_eq!(local_reference_problems("t", "fixed by INTERFACE.md").len(), 1);
    let table = "| a | `max|u|` |\n| b | `max\\|u\\|` |\n`x|y` outside a table\n";
    assert_eq!(broken_table_rows(table), [1]);
}
