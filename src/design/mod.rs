//! Mount design studies (placeholder, being written).
