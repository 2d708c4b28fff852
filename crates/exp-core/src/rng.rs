//! The seeded random number generator every crate uses, so one seed gives one result.

pub use rand::SeedableRng;

/// The workspace's deterministic generator: xoshiro256++, a portable algorithm whose output
/// is fixed by its specification (unlike `StdRng`, which may change between rand releases).
pub type DetRng = rand::rngs::Xoshiro256PlusPlus;

/// A generator from a 64-bit seed.
#[must_use]
pub fn rng_from_seed(seed: u64) -> DetRng {
    DetRng::seed_from_u64(seed)
}

/// A seed for the `index`-th independent stream derived from `seed` (splitmix64 mixing), so
/// parallel workers get uncorrelated streams that do not depend on the thread count.
#[must_use]
pub fn substream_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
