// Mathematical constants shared by every stage. Include with
//     //!include "common/constants.wgsl"
// (see src/gpu/shaders.rs). Values are the f32 roundings of the exact constants; they mirror
// the `std::f32::consts` values the CPU twins use.

const PI: f32 = 3.14159265358979;
const TWO_PI: f32 = 6.28318530717959;
const HALF_PI: f32 = 1.57079632679490;
const INV_PI: f32 = 0.318309886183791;
const INV_TWO_PI: f32 = 0.159154943091895;
const INV_FOUR_PI: f32 = 0.0795774715459477;
