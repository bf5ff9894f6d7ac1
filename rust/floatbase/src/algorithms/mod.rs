//! The rigid-body algorithms, one per file, each a free function `f(&model, &mut data, ...)`.
