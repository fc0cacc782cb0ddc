use dlst::case::run_case;
use dlst::params::{Layout, Params, Strategy};
use dlst::records::read_record;
use dlst::signal::SignalParams;
fn main() {
    let rec = read_record(std::path::Path::new("../shared/ground_motions/RSN15_KERN_TAF021.AT2"), None).unwrap();
    let sp = SignalParams::default();
    let t0 = std::time::Instant::now();
    for (name, p) in [
        ("EHST", Params { layout: Layout::Ehst, ..Params::default() }),
        ("S1 bc", Params::default()),
        ("S1 nobc", Params { base_compensation: false, ..Params::default() }),
        ("S2", Params { strategy: Strategy::Two, ..Params::default() }),
    ] {
        let r = run_case(&p, &sp, &rec).unwrap();
        let m = &r.metrics;
        println!("{name:8} E table {:.3}% E lower {:?} maxrel {:?} mm max u1 {:.3} mm", m.e_table*100.0, m.e_lower.map(|e| e*100.0), m.max_relative.map(|x| x*1e3), m.max_u_lower*1e3);
    }
    println!("{:?}", t0.elapsed());
}
