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

/// A stream index for a name (64-bit FNV-1a of its UTF-8 bytes), for streams keyed by what
/// they are rather than by where they sit in a list: `substream_seed(seed, name_index("maze"))`
/// is the same whatever else is listed with it, on every platform and release (unlike
/// `std`'s `DefaultHasher`, whose algorithm is unspecified).
///
/// ```
/// use exp_core::rng::name_index;
/// assert_eq!(name_index(""), 0xcbf2_9ce4_8422_2325); // the FNV-1a offset basis
/// assert_eq!(name_index("a"), 0xaf63_dc4c_8601_ec8c); // the published FNV-1a test vector
/// assert_ne!(name_index("maze"), name_index("mazf"));
/// ```
#[must_use]
pub fn name_index(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
