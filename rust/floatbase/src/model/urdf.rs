//! URDF loader (to be written).
