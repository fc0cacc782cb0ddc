//! The packager's `--set` baking without building the binary: the resources file reads back to
//! the baked defaults, the model description's starts and GUID come from the same set, and a
//! record given twice is refused. (The packaged FMUs themselves are run by
//! tests/python/test_conformance.py.)

use dlst::fmi::dlst::{baked_defaults, parse_baked_parameters, BAKED_PARAMETERS_FILE};
use dlst::fmi::variables::{guid, guid_of};
use dlst::settings::{apply, parse_set};
use dlst_fmu::{model_description_xml, Baked};
use std::path::Path;

fn baked(sets: &[&str]) -> Result<Baked, String> {
    Baked::new(&sets.iter().map(|s| parse_set(s).unwrap()).collect::<Vec<_>>())
}

#[test]
fn the_resources_file_is_read_back_as_the_baked_defaults() {
    let b = baked(&["layout=ehst", "m2=12345.678901234567", "baseCompensation=off", "signal.seed=-2"]).unwrap();
    let text = b.file_text().unwrap();
    assert_eq!(text, "layout=1\nm2=12345.678901234567\nbaseCompensation=false\nsignal.seed=-2\n");
    let mut read = dlst::config::Config::default();
    apply(&mut read, &parse_baked_parameters(&text).unwrap(), "").unwrap();
    assert_eq!(read, b.defaults);
    let dir = std::env::temp_dir().join(format!("dlst-baking-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(BAKED_PARAMETERS_FILE), &text).unwrap();
    assert_eq!(baked_defaults(Some(&dir)).unwrap(), b.defaults);
    std::fs::write(dir.join(BAKED_PARAMETERS_FILE), "m2=1\nm2=2\n").unwrap();
    let e = baked_defaults(Some(&dir)).unwrap_err();
    assert!(e.contains(BAKED_PARAMETERS_FILE) && e.contains("given twice"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(Baked::default().file_text().is_none());
}

#[test]
fn the_description_takes_its_starts_and_guid_from_the_baked_set() {
    let plain = model_description_xml(None, &Baked::default()).unwrap();
    assert!(plain.contains(&format!("guid=\"{}\"", guid())));
    let b = baked(&["strategy=2"]).unwrap();
    let xml = model_description_xml(None, &b).unwrap();
    let g = guid_of(&b.defaults);
    assert_ne!(g, guid());
    assert!(xml.contains(&format!("guid=\"{g}\"")), "the GUID the binary expects");
    let strategy = xml.split("name=\"strategy\"").nth(1).unwrap();
    assert!(strategy[..strategy.find("</ScalarVariable>").unwrap()].contains("start=\"2\""));
}

#[test]
fn a_record_is_baked_once() {
    let b = baked(&["signal.file=other.AT2"]).unwrap();
    let e = model_description_xml(Some(Path::new("taft.AT2")), &b).unwrap_err();
    assert!(e.contains("signal.file is given twice"), "{e}");
    assert!(baked(&["signal.file=a\nb"]).unwrap_err().contains("one line"));
}
