//! Tests of the certificate checker: see the parent module.
