//! A small seeded random generator (SplitMix64) for property tests and random clouds.
//!
//! Deterministic across platforms and runs: a failing case is reproduced by its seed and index,
//! which [`cases`] prints on failure.

use std::ops::Range;

/// SplitMix64 (Steele, Lea & Flood 2014): 64 bits of state, passes BigCrush, good enough to
/// draw test cases.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform number in `[0, 1)`.
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A uniform number in `range` (`start` included, `end` excluded).
    pub fn range_f32(&mut self, range: Range<f32>) -> f32 {
        range.start + (range.end - range.start) * self.unit()
    }

    /// A uniform integer in `range` (`start` included, `end` excluded; an empty range gives
    /// `start`).
    pub fn range_usize(&mut self, range: Range<usize>) -> usize {
        let span = range.end.saturating_sub(range.start) as u64;
        if span == 0 {
            return range.start;
        }
        range.start + (self.next_u64() % span) as usize
    }

    /// `true` with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        self.unit() < p
    }

    /// One of `items`, each with the weight given beside it.
    pub fn weighted<T: Copy>(&mut self, items: &[(u32, T)]) -> T {
        let total: u32 = items.iter().map(|(w, _)| w).sum();
        let mut pick = (self.next_u64() % u64::from(total.max(1))) as u32;
        for &(w, item) in items {
            if pick < w {
                return item;
            }
            pick -= w;
        }
        items[items.len() - 1].1
    }

    /// A number that exercises validation: NaN, ±∞, ±0, the extremes, or a uniform draw.
    pub fn any_number(&mut self) -> f32 {
        match self.range_usize(0..9) {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            3 => 0.0,
            4 => -0.0,
            5 => f32::MAX,
            6 => f32::MIN_POSITIVE,
            7 => self.range_f32(-1.0e3..1.0e3),
            _ => self.range_f32(-1.0..1.0),
        }
    }

    /// A string of up to `max_len` characters drawn from `alphabet`.
    pub fn string_from(&mut self, alphabet: &str, max_len: usize) -> String {
        let chars: Vec<char> = alphabet.chars().collect();
        let len = self.range_usize(0..max_len + 1);
        (0..len)
            .map(|_| chars[self.range_usize(0..chars.len())])
            .collect()
    }
}

/// Runs `check` on `count` cases drawn from generators seeded `seed`, `seed + 1`, …; a panic
/// inside a case is reported with the seed that reproduces it.
pub fn cases(seed: u64, count: u64, mut check: impl FnMut(&mut Rng)) {
    for i in 0..count {
        let case_seed = seed.wrapping_add(i);
        let mut rng = Rng::new(case_seed);
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(&mut rng)));
        if let Err(panic) = result {
            eprintln!("property case {i} failed: reproduce with Rng::new({case_seed:#x})");
            std::panic::resume_unwind(panic);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_stay_in_their_ranges_and_cover_them() {
        let mut rng = Rng::new(7);
        let mut seen = [false; 10];
        for _ in 0..10_000 {
            let u = rng.unit();
            assert!((0.0..1.0).contains(&u));
            let k = rng.range_usize(3..13);
            assert!((3..13).contains(&k));
            seen[k - 3] = true;
            let x = rng.range_f32(-2.0..5.0);
            assert!((-2.0..5.0).contains(&x));
        }
        assert!(seen.iter().all(|s| *s), "every integer of the range drawn");
    }

    #[test]
    fn the_same_seed_gives_the_same_sequence() {
        let a: Vec<u64> = (0..5)
            .scan(Rng::new(42), |r, _| Some(r.next_u64()))
            .collect();
        let b: Vec<u64> = (0..5)
            .scan(Rng::new(42), |r, _| Some(r.next_u64()))
            .collect();
        let c: Vec<u64> = (0..5)
            .scan(Rng::new(43), |r, _| Some(r.next_u64()))
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
