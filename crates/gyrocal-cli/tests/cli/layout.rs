//! README's layout section is true to the crate graph: the crates are listed top to bottom
//! along the data path, and every crate imports only crates listed below it.

use std::path::Path;

#[test]
fn every_crate_imports_only_crates_below_it_in_the_readme() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let layout = readme
        .split("## Layout")
        .nth(1)
        .expect("README has a Layout section");
    let order: Vec<String> = layout
        .lines()
        .filter_map(|l| l.strip_prefix("crates/"))
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect();
    let on_disk: Vec<String> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for c in &on_disk {
        assert!(
            order.contains(c),
            "crates/{c} is missing from README's layout"
        );
    }
    for (k, c) in order.iter().enumerate() {
        let toml = std::fs::read_to_string(root.join("crates").join(c).join("Cargo.toml"))
            .unwrap_or_else(|_| panic!("README lists crates/{c}, which does not exist"));
        // the normal dependencies (tests may use crates above)
        let deps = toml
            .split("\n[")
            .filter(|sec| {
                sec.starts_with("dependencies]")
                    || sec.contains("dependencies]") && !sec.contains("dev-dependencies]")
            })
            .collect::<Vec<_>>()
            .join("\n");
        for (j, other) in order.iter().enumerate() {
            let uses = deps
                .lines()
                .any(|l| l.split(['=', '.', ' ']).next() == Some(other.as_str()));
            if uses {
                assert!(
                    j > k,
                    "crates/{c} imports {other}, which README's layout lists above it"
                );
            }
        }
    }
}
