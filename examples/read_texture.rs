//! Reads one image as a texture and prints its size: `cargo run --example
//! read_texture FILE` (for looking at what a fuzzed image does).
fn main() {
    let path = std::env::args().nth(1).expect("usage: read_texture FILE");
    match caustic::scene::images::load_image(path.as_ref(), caustic::texture::Encoding::Srgb) {
        Ok(t) => println!("{} x {}", t.width, t.height),
        Err(e) => println!("error: {e}"),
    }
}
