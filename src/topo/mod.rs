//! Persistent homology: the persistence engine and barcodes.
