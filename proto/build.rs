//! Compiles the .proto files in-process with protox, so no system protoc is needed.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=heredity");
    let fds = protox::compile(
        ["heredity/v1/genotype.proto", "heredity/v1/worker.proto"],
        ["."],
    )?;
    tonic_prost_build::configure().compile_fds(fds)?;
    Ok(())
}
