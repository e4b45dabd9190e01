//! Links with cortex-m-rt's `link.x`; the memory layout (`memory.x`: 1 MiB flash at
//! 0x0800_0000, 96 KiB SRAM1 at 0x2000_0000) comes from embassy-stm32's `memory-x` feature.
fn main() {
    println!("cargo:rustc-link-arg-bins=--nmagic");
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    println!("cargo:rerun-if-changed=build.rs");
}
