//! The part of HDF5 the snapshots need, written and read without the HDF5 library: superblock
//! version 2, version-2 object headers, groups with their links in the header ("compact"
//! storage), contiguous datasets and attributes of f64, u8, u32 and u64 (scalars or arrays) and
//! scalar variable-length UTF-8 strings (held in a global heap collection). The layouts are
//! those of the HDF5 File Format Specification, version 3.0 (§II.A.2, §III.A.2, §IV.A.2.b,
//! d, f, i, k, m, v, §III.E); every checksum is Jenkins' lookup3 `hashlittle`.
//!
//! The file only ever grows, and a change becomes visible in one small write: [`Writer::commit`]
//! appends the new objects and a new root group at the end of the file, flushes and syncs them,
//! then rewrites the 48-byte superblock, which names the root group and the end of the file.
//! A process killed at any moment leaves the last committed file whole; what lies past its
//! end is cut off by the next [`Writer::append`]. Nothing committed is ever overwritten: the
//! roots a commit replaces (about 22 bytes per link each) and the members [`Writer::remove`]
//! unlinks stay in the file unreferenced, as space that HDF5's own unlink leaves.

use std::borrow::Cow;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::{Error, Result};

const SIGNATURE: [u8; 8] = [0x89, b'H', b'D', b'F', b'\r', b'\n', 0x1a, b'\n'];
/// The "undefined address" of the format.
const UNDEF: u64 = u64::MAX;
const SUPERBLOCK: u64 = 48;
/// Object header prefix: "OHDR", version, flags (chunk size in 4 bytes), chunk size.
const PREFIX: usize = 10;
/// A global heap collection is at least this large (H5HG_MINSIZE).
const MIN_COLLECTION: usize = 4096;

const DATASPACE: u8 = 0x01;
const LINK_INFO: u8 = 0x02;
const DATATYPE: u8 = 0x03;
const LINK: u8 = 0x06;
const LAYOUT: u8 = 0x08;
const GROUP_INFO: u8 = 0x0A;
const ATTRIBUTE: u8 = 0x0C;

/// The values of a dataset or attribute.
#[derive(Clone, Debug, PartialEq)]
pub enum Values<'a> {
    F64(Cow<'a, [f64]>),
    U8(Cow<'a, [u8]>),
    U32(Cow<'a, [u32]>),
    U64(Cow<'a, [u64]>),
    /// One UTF-8 string (a scalar only).
    Text(Cow<'a, str>),
}

impl Values<'_> {
    /// The number of values.
    pub fn len(&self) -> usize {
        match self {
            Self::F64(v) => v.len(),
            Self::U8(v) => v.len(),
            Self::U32(v) => v.len(),
            Self::U64(v) => v.len(),
            Self::Text(_) => 1,
        }
    }

    /// The bytes of one value as stored (a string's: its heap ID).
    fn width(&self) -> usize {
        match self {
            Self::F64(_) | Self::U64(_) => 8,
            Self::U32(_) => 4,
            Self::U8(_) => 1,
            Self::Text(_) => 16,
        }
    }

    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values as f64 (exact for f64, u8 and u32, for u64 up to 2⁵³), or None for a string.
    pub fn to_f64(&self) -> Option<Vec<f64>> {
        match self {
            Self::F64(v) => Some(v.to_vec()),
            Self::U8(v) => Some(v.iter().map(|&x| f64::from(x)).collect()),
            Self::U32(v) => Some(v.iter().map(|&x| f64::from(x)).collect()),
            Self::U64(v) => Some(v.iter().map(|&x| x as f64).collect()),
            Self::Text(_) => None,
        }
    }

    fn datatype(&self) -> Vec<u8> {
        match self {
            Self::F64(_) => {
                // class 1 version 1: little-endian, implied leading mantissa bit, sign at bit 63;
                // offset 0, precision 64, exponent at bit 52 (11 bits), mantissa at 0 (52 bits), bias 1023
                let mut t = vec![0x11, 0x20, 63, 0];
                t.extend(8u32.to_le_bytes());
                t.extend([0, 0, 64, 0, 52, 11, 0, 52]);
                t.extend(1023u32.to_le_bytes());
                t
            }
            Self::U8(_) => unsigned(1),
            Self::U32(_) => unsigned(4),
            Self::U64(_) => unsigned(8),
            // class 9 version 1: a string, null-terminated, UTF-8; 16 bytes (length, heap ID); base u8
            Self::Text(_) => [vec![0x19, 0x01, 0x01, 0x00], 16u32.to_le_bytes().to_vec(), unsigned(1)].concat(),
        }
    }
}

/// The datatype of an unsigned little-endian integer of `size` bytes (class 0 version 1).
fn unsigned(size: u32) -> Vec<u8> {
    let mut t = vec![0x10, 0, 0, 0];
    t.extend(size.to_le_bytes());
    t.extend(0u16.to_le_bytes());
    t.extend((8 * size as u16).to_le_bytes());
    t
}

impl From<Vec<f64>> for Values<'static> {
    fn from(v: Vec<f64>) -> Self {
        Self::F64(v.into())
    }
}

impl<'a> From<&'a [f64]> for Values<'a> {
    fn from(v: &'a [f64]) -> Self {
        Self::F64(v.into())
    }
}

impl<'a> From<&'a [u8]> for Values<'a> {
    fn from(v: &'a [u8]) -> Self {
        Self::U8(v.into())
    }
}

impl From<Vec<u32>> for Values<'static> {
    fn from(v: Vec<u32>) -> Self {
        Self::U32(v.into())
    }
}

impl From<Vec<u64>> for Values<'static> {
    fn from(v: Vec<u64>) -> Self {
        Self::U64(v.into())
    }
}

/// Values and their shape (empty: a scalar).
#[derive(Clone, Debug, PartialEq)]
pub struct Array<'a> {
    pub shape: Vec<u64>,
    pub values: Values<'a>,
}

impl<'a> Array<'a> {
    /// One value.
    pub fn scalar(values: impl Into<Values<'a>>) -> Self {
        Self {
            shape: Vec::new(),
            values: values.into(),
        }
    }

    /// A 1-D array.
    pub fn list(values: impl Into<Values<'a>>) -> Self {
        let values = values.into();
        Self {
            shape: vec![values.len() as u64],
            values,
        }
    }

    /// An array of `shape`, the last axis fastest.
    pub fn shaped(shape: Vec<u64>, values: impl Into<Values<'a>>) -> Self {
        Self {
            shape,
            values: values.into(),
        }
    }

    fn dataspace(&self) -> Vec<u8> {
        // version 2, rank, no maximum dimensions, type scalar (0) or simple (1)
        let mut s = vec![2, self.shape.len() as u8, 0, u8::from(!self.shape.is_empty())];
        for n in &self.shape {
            s.extend(n.to_le_bytes());
        }
        s
    }
}

/// A group to write: attributes, datasets and groups, in the order given.
#[derive(Default)]
pub struct Group<'a> {
    pub attributes: Vec<(&'a str, Array<'a>)>,
    pub datasets: Vec<(&'a str, Array<'a>)>,
    pub groups: Vec<(&'a str, Group<'a>)>,
}

/// An HDF5 file being written; see the module documentation for its commits.
pub struct Writer {
    out: BufWriter<File>,
    path: PathBuf,
    /// Where the next object goes.
    len: u64,
    /// The root group's members: name and object header address.
    links: Vec<(String, u64)>,
    /// The root group's attribute messages, the same in every commit.
    root_attributes: Vec<u8>,
}

impl Writer {
    /// Creates the file at `path` (replacing one there) with `attributes` on its root group.
    pub fn create(path: &Path, attributes: &[(&str, Array)]) -> Result<Self> {
        let file = File::create(path).map_err(|e| io(path, e))?;
        let mut w = Self {
            out: BufWriter::with_capacity(1 << 20, file),
            path: path.into(),
            len: 0,
            links: Vec::new(),
            root_attributes: Vec::new(),
        };
        w.put(&[0; SUPERBLOCK as usize])?;
        let mut messages = Vec::new();
        for (name, a) in attributes {
            let data = w.attribute(name, a)?;
            message(&mut messages, ATTRIBUTE, &data);
        }
        w.root_attributes = messages;
        w.commit()?;
        Ok(w)
    }

    /// Opens the file at `path`, written by this module, to go on with it: what lies past the
    /// last commit is dropped.
    pub fn append(path: &Path) -> Result<Self> {
        let r = Reader::open(path)?;
        let root = r.object(r.root)?;
        let file = OpenOptions::new().write(true).open(path).map_err(|e| io(path, e))?;
        file.set_len(r.eof).map_err(|e| io(path, e))?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        out.seek(SeekFrom::Start(r.eof)).map_err(|e| io(path, e))?;
        Ok(Self {
            out,
            path: path.into(),
            len: r.eof,
            links: root.links,
            root_attributes: root.attribute_messages,
        })
    }

    /// The names of the root group's members.
    pub fn members(&self) -> impl Iterator<Item = &str> {
        self.links.iter().map(|l| l.0.as_str())
    }

    /// Writes `group` as member `name` of the root group (seen from the next commit on).
    pub fn add(&mut self, name: &str, group: &Group) -> Result<()> {
        let address = self.group(group, &[])?;
        self.link(name, address);
        Ok(())
    }

    /// Writes `group` with `links` (objects written before) as members beside its own, linked
    /// from nowhere yet; its address, for [`Self::link`] or another group's `links`.
    pub fn object(&mut self, group: &Group, links: &[(&str, u64)]) -> Result<u64> {
        self.group(group, links)
    }

    /// Writes the dataset `a`, linked from nowhere yet; its address (as [`Self::object`]'s).
    pub fn array(&mut self, a: &Array) -> Result<u64> {
        self.dataset(a)
    }

    /// Makes the object at `address` member `name` of the root group, in the place of a
    /// member of that name (seen from the next commit on).
    pub fn link(&mut self, name: &str, address: u64) {
        match self.links.iter_mut().find(|l| l.0 == name) {
            Some(l) => l.1 = address,
            None => self.links.push((name.into(), address)),
        }
    }

    /// Unlinks member `name` of the root group (from the next commit on).
    pub fn remove(&mut self, name: &str) {
        self.links.retain(|l| l.0 != name);
    }

    /// Makes what was added and removed part of the file: appends the root group, syncs, and
    /// rewrites the superblock.
    pub fn commit(&mut self) -> Result<()> {
        let links: Vec<(&str, u64)> = self.links.iter().map(|l| (l.0.as_str(), l.1)).collect();
        let mut messages = group_messages(&links);
        messages.extend_from_slice(&self.root_attributes);
        let root = self.put(&object_header(&messages))?;
        let path = self.path.clone();
        self.out.flush().map_err(|e| io(&path, e))?;
        self.out.get_ref().sync_data().map_err(|e| io(&path, e))?;
        let mut s = SIGNATURE.to_vec();
        s.extend([2, 8, 8, 0]);
        for a in [0, UNDEF, self.len, root] {
            s.extend(a.to_le_bytes());
        }
        s.extend(lookup3(&s).to_le_bytes());
        let file = self.out.get_mut();
        file.seek(SeekFrom::Start(0))
            .and_then(|_| file.write_all(&s))
            .and_then(|_| file.seek(SeekFrom::Start(self.len)))
            .map_err(|e| io(&path, e))?;
        Ok(())
    }

    /// Appends `bytes`; their address.
    fn put(&mut self, bytes: &[u8]) -> Result<u64> {
        let at = self.len;
        self.out.write_all(bytes).map_err(|e| io(&self.path, e))?;
        self.len += bytes.len() as u64;
        Ok(at)
    }

    /// Writes a group's datasets, subgroups and header; the header's address. `links` are
    /// members written before.
    fn group(&mut self, g: &Group, links: &[(&str, u64)]) -> Result<u64> {
        let mut members = links.to_vec();
        for (name, a) in &g.datasets {
            members.push((name, self.dataset(a)?));
        }
        for (name, sub) in &g.groups {
            members.push((name, self.group(sub, &[])?));
        }
        let mut messages = group_messages(&members);
        for (name, a) in &g.attributes {
            let data = self.attribute(name, a)?;
            message(&mut messages, ATTRIBUTE, &data);
        }
        self.put(&object_header(&messages))
    }

    /// Writes a dataset's values and header; the header's address.
    fn dataset(&mut self, a: &Array) -> Result<u64> {
        let at = self.len;
        if !a.values.is_empty() {
            self.raw(&a.values)?;
        }
        self.dataset_header(a, at)
    }

    /// A dataset of f64 of `shape` (its values empty), its values written from `values` as
    /// they come, so that they are never held whole.
    pub fn streamed(&mut self, shape: Vec<u64>, values: impl Iterator<Item = f64>) -> Result<u64> {
        let at = self.len;
        for x in values {
            self.out.write_all(&x.to_le_bytes()).map_err(|e| io(&self.path, e))?;
            self.len += 8;
        }
        self.dataset_header(&Array::shaped(shape, Vec::<f64>::new()), at)
    }

    /// The header of dataset `a` whose values were written from `at` to the end.
    fn dataset_header(&mut self, a: &Array, at: u64) -> Result<u64> {
        let (address, size) = if self.len == at { (UNDEF, 0) } else { (at, self.len - at) };
        let mut layout = vec![3, 1];
        layout.extend(address.to_le_bytes());
        layout.extend(size.to_le_bytes());
        let mut messages = Vec::new();
        message(&mut messages, DATASPACE, &a.dataspace());
        message(&mut messages, DATATYPE, &a.values.datatype());
        message(&mut messages, LAYOUT, &layout);
        self.put(&object_header(&messages))
    }

    /// Appends the values' bytes, little-endian; a string goes into a heap collection and its
    /// heap ID is returned instead.
    fn raw(&mut self, v: &Values) -> Result<Vec<u8>> {
        let e = |e| io(&self.path, e);
        match v {
            Values::F64(v) => v.iter().try_for_each(|x| self.out.write_all(&x.to_le_bytes())).map_err(e)?,
            Values::U8(v) => self.out.write_all(v).map_err(e)?,
            Values::U32(v) => v.iter().try_for_each(|x| self.out.write_all(&x.to_le_bytes())).map_err(e)?,
            Values::U64(v) => v.iter().try_for_each(|x| self.out.write_all(&x.to_le_bytes())).map_err(e)?,
            Values::Text(t) => {
                let collection = self.put(&heap_collection(t.as_bytes()))?;
                let mut id = (t.len() as u32).to_le_bytes().to_vec();
                id.extend(collection.to_le_bytes());
                id.extend(1u32.to_le_bytes());
                return Ok(id);
            }
        }
        self.len += (v.width() * v.len()) as u64;
        Ok(Vec::new())
    }

    /// The data of an attribute message (version 3, ASCII name).
    fn attribute(&mut self, name: &str, a: &Array) -> Result<Vec<u8>> {
        let (datatype, dataspace) = (a.values.datatype(), a.dataspace());
        let mut m = vec![3, 0];
        for n in [name.len() + 1, datatype.len(), dataspace.len()] {
            m.extend((n as u16).to_le_bytes());
        }
        m.push(0);
        m.extend(name.as_bytes());
        m.push(0);
        m.extend(datatype);
        m.extend(dataspace);
        match &a.values {
            Values::Text(_) => m.extend(self.raw(&a.values)?),
            Values::F64(v) => v.iter().for_each(|x| m.extend(x.to_le_bytes())),
            Values::U8(v) => m.extend(v.iter()),
            Values::U32(v) => v.iter().for_each(|x| m.extend(x.to_le_bytes())),
            Values::U64(v) => v.iter().for_each(|x| m.extend(x.to_le_bytes())),
        }
        Ok(m)
    }
}

/// Appends a header message (type, size, no flags, data).
fn message(messages: &mut Vec<u8>, kind: u8, data: &[u8]) {
    messages.push(kind);
    messages.extend((data.len() as u16).to_le_bytes());
    messages.push(0);
    messages.extend(data);
}

/// The link info, group info and link messages of a group with compact links.
fn group_messages(links: &[(&str, u64)]) -> Vec<u8> {
    let mut m = Vec::new();
    let mut info = vec![0, 0];
    info.extend(UNDEF.to_le_bytes());
    info.extend(UNDEF.to_le_bytes());
    message(&mut m, LINK_INFO, &info);
    message(&mut m, GROUP_INFO, &[0, 0]);
    for (name, address) in links {
        // version 1, a hard link, the name's length in 1 byte (flags 0) or 2 (flags 1)
        let mut l = match name.len() < 256 {
            true => vec![1, 0, name.len() as u8],
            false => [vec![1, 1], (name.len() as u16).to_le_bytes().to_vec()].concat(),
        };
        l.extend(name.as_bytes());
        l.extend(address.to_le_bytes());
        message(&mut m, LINK, &l);
    }
    m
}

/// A version-2 object header holding `messages`.
fn object_header(messages: &[u8]) -> Vec<u8> {
    let mut h = b"OHDR".to_vec();
    h.extend([2, 2]);
    h.extend((messages.len() as u32).to_le_bytes());
    h.extend(messages);
    h.extend(lookup3(&h).to_le_bytes());
    h
}

/// A global heap collection holding `data` as object 1, padded to the minimum size with a
/// free-space object.
fn heap_collection(data: &[u8]) -> Vec<u8> {
    let object = 16 + data.len().div_ceil(8) * 8;
    let size = MIN_COLLECTION.max(16 + object);
    let mut h = b"GCOL".to_vec();
    h.extend([1, 0, 0, 0]);
    h.extend((size as u64).to_le_bytes());
    h.extend([1, 0, 0, 0, 0, 0, 0, 0]);
    h.extend((data.len() as u64).to_le_bytes());
    h.extend(data);
    h.resize(16 + object, 0);
    let free = size - h.len();
    if free >= 16 {
        h.extend([0; 8]);
        h.extend((free as u64).to_le_bytes());
    }
    h.resize(size, 0);
    h
}

/// An object read back: its links, attributes and (for a dataset) where its values lie.
#[derive(Debug)]
pub struct Object {
    pub links: Vec<(String, u64)>,
    pub attributes: Vec<(String, Array<'static>)>,
    /// A dataset's shape, element type (a [`Values`] with no values) and contiguous storage.
    dataset: Option<(Vec<u64>, Values<'static>, u64)>,
    /// The attribute messages as stored.
    attribute_messages: Vec<u8>,
}

impl Object {
    /// The attribute `name`.
    pub fn attribute(&self, name: &str) -> Option<&Array<'static>> {
        self.attributes.iter().find(|a| a.0 == name).map(|a| &a.1)
    }

    /// The address of member `name`.
    pub fn member(&self, name: &str) -> Option<u64> {
        self.links.iter().find(|l| l.0 == name).map(|l| l.1)
    }
}

/// A reader of the files [`Writer`] writes; errors name the file.
pub struct Reader {
    file: File,
    path: PathBuf,
    eof: u64,
    root: u64,
}

impl Reader {
    /// Opens `path` and reads its superblock.
    pub fn open(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|e| io(path, e))?;
        let mut r = Self {
            file,
            path: path.into(),
            eof: SUPERBLOCK,
            root: 0,
        };
        let s = r.bytes(0, SUPERBLOCK as usize)?;
        if s[..8] != SIGNATURE || s[8..12] != [2, 8, 8, 0] {
            return Err(r.bad(0, "not an HDF5 file with a version-2 superblock"));
        }
        if lookup3(&s[..44]).to_le_bytes() != s[44..48] {
            return Err(r.bad(0, "the superblock's checksum does not match"));
        }
        r.eof = u64_at(&s, 28);
        r.root = u64_at(&s, 36);
        let size = r.file.metadata().map_err(|e| io(path, e))?.len();
        if size < r.eof {
            return Err(r.bad(0, &format!("truncated: {size} bytes, the superblock says {}", r.eof)));
        }
        Ok(r)
    }

    /// The root group.
    pub fn root(&self) -> Result<Object> {
        self.object(self.root)
    }

    /// The object at `path` below the root (names joined by `/`).
    pub fn get(&self, path: &str) -> Result<Object> {
        let mut o = self.root()?;
        for name in path.split('/').filter(|n| !n.is_empty()) {
            o = self.child(&o, name)?;
        }
        Ok(o)
    }

    /// Member `name` of group `o`.
    pub fn child(&self, o: &Object, name: &str) -> Result<Object> {
        let address = o.member(name).ok_or_else(|| self.bad(0, &format!("there is no member {name}")))?;
        self.object(address)
    }

    /// The values of dataset `o`.
    pub fn values(&self, o: &Object) -> Result<Array<'static>> {
        let (shape, kind, address) = o.dataset.clone().ok_or_else(|| self.bad(0, "not a dataset"))?;
        let n = shape.iter().product::<u64>() as usize;
        let raw = match n {
            0 => Vec::new(),
            _ => self.bytes(address, n * kind.width())?,
        };
        Ok(Array::shaped(shape, decode(&kind, &raw)))
    }

    fn bytes(&self, at: u64, n: usize) -> Result<Vec<u8>> {
        if at.saturating_add(n as u64) > self.eof {
            return Err(self.bad(at, "past the end of the file"));
        }
        let mut b = vec![0; n];
        let mut file = &self.file;
        file.seek(SeekFrom::Start(at))
            .and_then(|_| file.read_exact(&mut b))
            .map_err(|e| io(&self.path, e))?;
        Ok(b)
    }

    fn bad(&self, at: u64, what: &str) -> Error {
        Error::Format {
            path: self.path.display().to_string(),
            message: format!("at byte {at}: {what}"),
        }
    }

    /// Reads the object header at `at`.
    fn object(&self, at: u64) -> Result<Object> {
        let prefix = self.bytes(at, PREFIX)?;
        if &prefix[..4] != b"OHDR" || prefix[4..6] != [2, 2] {
            return Err(self.bad(at, "not an object header of the kind sph writes"));
        }
        let size = u32::from_le_bytes(prefix[6..10].try_into().expect("4 bytes")) as usize;
        let h = self.bytes(at, PREFIX + size + 4)?;
        if lookup3(&h[..PREFIX + size]).to_le_bytes() != h[PREFIX + size..] {
            return Err(self.bad(at, "the object header's checksum does not match"));
        }
        let mut o = Object {
            links: Vec::new(),
            attributes: Vec::new(),
            dataset: None,
            attribute_messages: Vec::new(),
        };
        let (mut shape, mut kind, mut address) = (None, None, None);
        let mut p = PREFIX;
        while p + 4 <= PREFIX + size {
            let (t, n) = (h[p], u16::from_le_bytes([h[p + 1], h[p + 2]]) as usize);
            let m = h
                .get(p + 4..p + 4 + n)
                .ok_or_else(|| self.bad(at, "a message runs past its header"))?;
            match t {
                LINK => o.links.push(self.link(at, m)?),
                ATTRIBUTE => {
                    o.attributes.push(self.attribute(at, m)?);
                    o.attribute_messages.extend_from_slice(&h[p..p + 4 + n]);
                }
                DATASPACE => shape = Some(self.dataspace(at, m)?.0),
                DATATYPE => kind = Some(self.datatype(at, m)?.0),
                LAYOUT if m.len() == 18 && m[..2] == [3, 1] => address = Some(u64_at(m, 2)),
                LINK_INFO | GROUP_INFO => {}
                _ => return Err(self.bad(at, &format!("a header message of type {t}, which sph does not write"))),
            }
            p += 4 + n;
        }
        if let (Some(s), Some(k), Some(a)) = (shape, kind, address) {
            o.dataset = Some((s, k, a));
        }
        Ok(o)
    }

    fn link(&self, at: u64, m: &[u8]) -> Result<(String, u64)> {
        let (n, start) = match m.get(..2) {
            Some([1, 0]) => (m.get(2).copied().map(usize::from), 3),
            Some([1, 1]) => (m.get(2..4).map(|b| u16::from_le_bytes([b[0], b[1]]) as usize), 4),
            _ => (None, 0),
        };
        let name = n.and_then(|n| m.get(start..start + n));
        match (name, n) {
            (Some(name), Some(n)) if m.len() == start + n + 8 => Ok((String::from_utf8_lossy(name).into_owned(), u64_at(m, start + n))),
            _ => Err(self.bad(at, "a link of a kind sph does not write")),
        }
    }

    /// An attribute's name and value.
    fn attribute(&self, at: u64, m: &[u8]) -> Result<(String, Array<'static>)> {
        if m.len() < 9 || m[..2] != [3, 0] {
            return Err(self.bad(at, "an attribute of a version sph does not write"));
        }
        let len = |k: usize| u16::from_le_bytes([m[k], m[k + 1]]) as usize;
        let (name_len, type_len, space_len) = (len(2), len(4), len(6));
        let name_end = 9 + name_len;
        let (name, rest) = (m.get(9..name_end - 1), m.get(name_end..));
        let (Some(name), Some(rest)) = (name, rest) else {
            return Err(self.bad(at, "an attribute shorter than its fields"));
        };
        let name = String::from_utf8_lossy(name).into_owned();
        let (kind, _) = self.datatype(at, rest.get(..type_len).unwrap_or_default())?;
        let (shape, _) = self.dataspace(at, rest.get(type_len..type_len + space_len).unwrap_or_default())?;
        let data = &rest[(type_len + space_len).min(rest.len())..];
        if let Values::Text(_) = kind {
            if data.len() != 16 || u32::from_le_bytes(data[12..16].try_into().expect("4 bytes")) != 1 {
                return Err(self.bad(at, &format!("attribute {name}: a string of a kind sph does not write")));
            }
            let (n, collection) = (u32::from_le_bytes(data[..4].try_into().expect("4 bytes")) as usize, u64_at(data, 4));
            let head = self.bytes(collection, 16)?;
            let object = self.bytes(collection + 16, 16 + n)?;
            if &head[..4] != b"GCOL" || object[..2] != [1, 0] || u64_at(&object, 8) != n as u64 {
                return Err(self.bad(collection, &format!("attribute {name}: not the heap collection sph writes")));
            }
            let text =
                String::from_utf8(object[16..].to_vec()).map_err(|_| self.bad(collection, &format!("attribute {name}: not UTF-8")))?;
            return Ok((name, Array::scalar(Values::Text(text.into()))));
        }
        let n = shape.iter().product::<u64>() as usize;
        if data.len() != n * kind.width() {
            return Err(self.bad(at, &format!("attribute {name}: {} bytes for {n} values", data.len())));
        }
        Ok((name, Array::shaped(shape, decode(&kind, data))))
    }

    /// A dataspace's shape and its message's length.
    fn dataspace(&self, at: u64, m: &[u8]) -> Result<(Vec<u64>, usize)> {
        let rank = m.get(1).copied().unwrap_or(0) as usize;
        if m.len() != 4 + 8 * rank || m[0] != 2 || m[2] != 0 || m[3] != u8::from(rank > 0) {
            return Err(self.bad(at, "a dataspace of a kind sph does not write"));
        }
        Ok(((0..rank).map(|k| u64_at(m, 4 + 8 * k)).collect(), m.len()))
    }

    /// A datatype as a [`Values`] with no values, and its message's length.
    fn datatype(&self, at: u64, m: &[u8]) -> Result<(Values<'static>, usize)> {
        let known = [
            Values::F64(Cow::Borrowed(&[])),
            Values::U8(Cow::Borrowed(&[])),
            Values::U32(Cow::Borrowed(&[])),
            Values::U64(Cow::Borrowed(&[])),
            Values::Text(Cow::Borrowed("")),
        ];
        known
            .into_iter()
            .find(|k| k.datatype() == m)
            .map(|k| (k, m.len()))
            .ok_or_else(|| self.bad(at, "a datatype sph does not write (f64, u8, u32, u64 or a UTF-8 string)"))
    }
}

/// Values of `kind` from their little-endian bytes.
fn decode(kind: &Values, raw: &[u8]) -> Values<'static> {
    let words = || raw.chunks_exact(8).map(|c| c.try_into().expect("8 bytes"));
    match kind {
        Values::F64(_) => words().map(f64::from_le_bytes).collect::<Vec<_>>().into(),
        Values::U64(_) => words().map(u64::from_le_bytes).collect::<Vec<_>>().into(),
        Values::U32(_) => raw
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect::<Vec<_>>()
            .into(),
        _ => Values::U8(raw.to_vec().into()),
    }
}

fn u64_at(b: &[u8], k: usize) -> u64 {
    u64::from_le_bytes(b[k..k + 8].try_into().expect("8 bytes"))
}

fn io(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Bob Jenkins' lookup3 `hashlittle` with initial value 0, byte by byte: the checksum of
/// HDF5's metadata.
fn lookup3(key: &[u8]) -> u32 {
    let word = |b: &[u8]| b.iter().rev().fold(0u32, |w, &x| (w << 8) | u32::from(x));
    let mut a = 0xdead_beef_u32.wrapping_add(key.len() as u32);
    let (mut b, mut c) = (a, a);
    let mut k = key;
    while k.len() > 12 {
        a = a.wrapping_add(word(&k[..4]));
        b = b.wrapping_add(word(&k[4..8]));
        c = c.wrapping_add(word(&k[8..12]));
        // mix
        a = a.wrapping_sub(c) ^ c.rotate_left(4);
        c = c.wrapping_add(b);
        b = b.wrapping_sub(a) ^ a.rotate_left(6);
        a = a.wrapping_add(c);
        c = c.wrapping_sub(b) ^ b.rotate_left(8);
        b = b.wrapping_add(a);
        a = a.wrapping_sub(c) ^ c.rotate_left(16);
        c = c.wrapping_add(b);
        b = b.wrapping_sub(a) ^ a.rotate_left(19);
        a = a.wrapping_add(c);
        c = c.wrapping_sub(b) ^ b.rotate_left(4);
        b = b.wrapping_add(a);
        k = &k[12..];
    }
    if k.is_empty() {
        return c;
    }
    a = a.wrapping_add(word(&k[..k.len().min(4)]));
    b = b.wrapping_add(word(k.get(4..k.len().min(8)).unwrap_or_default()));
    c = c.wrapping_add(word(k.get(8..).unwrap_or_default()));
    // final
    c ^= b;
    c = c.wrapping_sub(b.rotate_left(14));
    a ^= c;
    a = a.wrapping_sub(c.rotate_left(11));
    b ^= a;
    b = b.wrapping_sub(a.rotate_left(25));
    c ^= b;
    c = c.wrapping_sub(b.rotate_left(16));
    a ^= c;
    a = a.wrapping_sub(c.rotate_left(4));
    b ^= a;
    b = b.wrapping_sub(a.rotate_left(14));
    c ^= b;
    c.wrapping_sub(b.rotate_left(24))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup3_matches_the_published_values() {
        assert_eq!(lookup3(b""), 0xdead_beef);
        assert_eq!(lookup3(b"Four score and seven years ago"), 0x1777_0551);
    }

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("sph-hdf5-{}-{name}.h5", std::process::id()))
    }

    #[test]
    fn what_is_committed_reads_back() {
        let path = temp("round-trip");
        let mut w = Writer::create(&path, &[("case", Array::scalar(Values::Text("a = 1\né".into())))]).unwrap();
        let step = Group {
            attributes: vec![("TimeValue", Array::scalar(vec![0.25])), ("steps", Array::scalar(vec![7u64]))],
            datasets: vec![
                ("x", Array::list(vec![1.0, -0.0, f64::NAN])),
                ("kind", Array::list(&[0u8, 1, 1][..])),
                ("index", Array::shaped(vec![3, 1], vec![0u32, 1, u32::MAX])),
                ("empty", Array::list(Vec::<f64>::new())),
            ],
            groups: vec![("sub", Group::default())],
        };
        w.add("Step#0", &step).unwrap();
        w.commit().unwrap();
        let committed = std::fs::metadata(&path).unwrap().len();
        w.add("Step#1", &Group::default()).unwrap();
        drop(w);
        assert!(std::fs::metadata(&path).unwrap().len() > committed);
        let r = Reader::open(&path).unwrap();
        let root = r.root().unwrap();
        assert_eq!(root.links.len(), 1, "Step#1 was never committed");
        assert_eq!(root.attribute("case").unwrap().values, Values::Text("a = 1\né".into()));
        let s = r.get("Step#0").unwrap();
        assert_eq!(s.attribute("steps").unwrap(), &Array::scalar(vec![7u64]));
        let x = r.values(&r.get("Step#0/x").unwrap()).unwrap().values.to_f64().unwrap();
        assert_eq!(
            x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            [1.0, -0.0, f64::NAN].map(f64::to_bits)
        );
        assert_eq!(r.values(&r.get("Step#0/kind").unwrap()).unwrap(), Array::list(&[0u8, 1, 1][..]));
        assert_eq!(
            r.values(&r.get("Step#0/index").unwrap()).unwrap(),
            Array::shaped(vec![3, 1], vec![0u32, 1, u32::MAX])
        );
        assert!(r.values(&r.get("Step#0/empty").unwrap()).unwrap().values.is_empty());
        assert!(r.get("Step#0/sub").unwrap().links.is_empty());

        let mut w = Writer::append(&path).unwrap();
        assert_eq!(
            std::fs::metadata(&path).unwrap().len(),
            committed,
            "what was not committed is cut off"
        );
        assert_eq!(w.members().collect::<Vec<_>>(), ["Step#0"]);
        w.remove("Step#0");
        w.commit().unwrap();
        let r = Reader::open(&path).unwrap();
        assert!(r.root().unwrap().links.is_empty());
        assert!(r.root().unwrap().attribute("case").is_some());
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_group_relinked_with_more_members_replaces_the_old_one() {
        let path = temp("relink");
        let mut w = Writer::create(&path, &[]).unwrap();
        let step = |x: f64| Group {
            datasets: vec![("x", Array::list(vec![x]))],
            ..Group::default()
        };
        let first = w.object(&step(1.0), &[]).unwrap();
        let parent = w.object(&Group::default(), &[("a", first)]).unwrap();
        w.link("parent", parent);
        w.commit().unwrap();
        let second = w.object(&step(2.0), &[]).unwrap();
        let parent = w.object(&Group::default(), &[("a", first), ("b", second)]).unwrap();
        w.link("parent", parent);
        w.commit().unwrap();
        let r = Reader::open(&path).unwrap();
        assert_eq!(r.root().unwrap().links.len(), 1);
        let x = |name: &str| r.values(&r.get(name).unwrap()).unwrap().values.to_f64().unwrap();
        assert_eq!((x("parent/a/x"), x("parent/b/x")), (vec![1.0], vec![2.0]));
        std::fs::remove_file(&path).unwrap();
    }
}
