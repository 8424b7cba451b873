//! With the `ffmpeg` feature the system libavcodec may decode AV1 through libdav1d; the dav1d C API
//! that the built-in AV1 decoder (rav1d) exports must not interpose over libdav1d's (libavcodec
//! crashed in `avcodec_send_packet` when it did).
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_FFMPEG").is_some() && std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        let script = std::path::Path::new(&std::env::var("OUT_DIR").expect("OUT_DIR")).join("hide-dav1d.ver");
        std::fs::write(&script, "{ local: dav1d_*; };\n").expect("writing the linker version script");
        println!("cargo:rustc-link-arg=-Wl,--version-script={}", script.display());
    }
}
