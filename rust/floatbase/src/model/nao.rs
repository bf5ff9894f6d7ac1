//! The built-in NAO H25 V5 (to be written).
