//! Prints the self-test transcript on the host (CI diffs it with the QEMU run).
fn main() {
    let mut s = String::new();
    let o = gyrocal_selftest::run(&mut s);
    print!("{s}");
    std::process::exit(if o.failures == 0 { 0 } else { 1 });
}
