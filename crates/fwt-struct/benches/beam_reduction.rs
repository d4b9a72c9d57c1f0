//! Cost of building and Craig-Bampton-reducing beam models (filled in with the beam module).

fn main() {
    divan::main();
}
