//! A classic CAN frame: an 11-bit identifier (CANopen uses no other), up to 8 data bytes, or
//! a remote request.

/// The largest 11-bit identifier.
pub const MAX_ID: u16 = 0x7FF;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CanFrame {
    pub id: u16,
    /// A remote transmission request (no data, `len` the length asked for).
    pub rtr: bool,
    pub len: u8,
    pub data: [u8; 8],
}

impl CanFrame {
    /// A data frame; `None` if the identifier is not 11 bits or there are more than 8 bytes.
    pub fn new(id: u16, data: &[u8]) -> Option<Self> {
        if id > MAX_ID || data.len() > 8 {
            return None;
        }
        let mut d = [0; 8];
        d[..data.len()].copy_from_slice(data);
        Some(Self {
            id,
            rtr: false,
            len: data.len() as u8,
            data: d,
        })
    }

    pub fn data(&self) -> &[u8] {
        &self.data[..usize::from(self.len.min(8))]
    }
}
