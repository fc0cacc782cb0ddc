mod common;

#[test]
fn print() {
    let md = common::sample();
    match md.to_xml() {
        Ok(x) => println!("{x}"),
        Err(e) => panic!("{e}"),
    }
}
