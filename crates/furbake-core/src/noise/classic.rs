pub fn generate(size: u32, frequency: f32, seed: u32) -> super::NoiseTexture { let _=(frequency,seed); super::NoiseTexture{size, rgba: vec![0; (size*size*4) as usize]} }
