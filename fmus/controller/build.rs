fn main() {
    // Symbols of static C archives pulled in by dependencies (fmi-sys' logger.c) must
    // not be exported: the FMU exports the fmi2 API and nothing else (checklist 3).
    println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs,ALL");
}
