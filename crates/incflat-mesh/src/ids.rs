//! Typed element ids (`u32` newtypes) and [`IndexVec`], a `Vec` indexed by one id type.
//!
//! Ids are 0-based. They are plain indices into the containers of one
//! [`crate::ManifoldMesh`]; an id from one mesh means nothing in another.

use std::fmt;
use std::marker::PhantomData;
use std::ops::{Index, IndexMut};

/// An element id: a `u32` index with a type.
pub trait Idx: Copy + Eq + Ord + fmt::Debug + 'static {
    /// The id for a 0-based index. Panics if the index does not fit in `u32`
    /// (meshes are limited to `u32::MAX` elements of each kind).
    fn new(index: usize) -> Self;
    /// The 0-based index.
    fn idx(self) -> usize;
}

macro_rules! define_id {
    ($(#[$doc:meta])* $name:ident, $prefix:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug, Default)]
        pub struct $name(pub u32);

        impl Idx for $name {
            #[inline]
            fn new(index: usize) -> Self {
                assert!(index <= u32::MAX as usize, "element index {index} does not fit in u32");
                Self(index as u32)
            }
            #[inline]
            fn idx(self) -> usize {
                self.0 as usize
            }
        }

        impl $name {
            /// The 0-based index as `usize`.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($prefix, "{}"), self.0)
            }
        }
    };
}

define_id!(
    /// A vertex, printed `v17`.
    VertexId, "v");
define_id!(
    /// A triangle, printed `f17`.
    FaceId, "f");
define_id!(
    /// An undirected edge, printed `e17`. Its halfedges are `2e` and `2e + 1`.
    EdgeId, "e");
define_id!(
    /// A directed halfedge, printed `h17`. Its twin is `h ^ 1`, its edge `h >> 1`.
    HalfedgeId, "h");
define_id!(
    /// A corner (a vertex of a face): corner `3f + i` is local vertex `i` of face `f`. Printed `c17`.
    CornerId, "c");
define_id!(
    /// A connected component (faces connected through shared edges), printed `comp17`.
    ComponentId, "comp");

/// A `Vec<T>` indexed by an id type `I` (after `ruff_index` / geometry-central containers).
#[derive(Clone, PartialEq)]
pub struct IndexVec<I: Idx, T> {
    raw: Vec<T>,
    _marker: PhantomData<fn(&I)>,
}

impl<I: Idx, T: fmt::Debug> fmt::Debug for IndexVec<I, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.raw.fmt(f)
    }
}

impl<I: Idx, T> Default for IndexVec<I, T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<I: Idx, T> IndexVec<I, T> {
    /// An empty container.
    pub fn new() -> Self {
        Self {
            raw: Vec::new(),
            _marker: PhantomData,
        }
    }
    /// Wraps a plain vector; element `i` gets id `I::new(i)`.
    pub fn from_vec(raw: Vec<T>) -> Self {
        Self {
            raw,
            _marker: PhantomData,
        }
    }
    /// `n` copies of `value`.
    pub fn from_elem(value: T, n: usize) -> Self
    where
        T: Clone,
    {
        Self::from_vec(vec![value; n])
    }
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.raw.len()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }
    /// Appends and returns the new element's id.
    pub fn push(&mut self, value: T) -> I {
        let id = I::new(self.raw.len());
        self.raw.push(value);
        id
    }
    /// The elements in id order.
    pub fn iter(&self) -> std::slice::Iter<'_, T> {
        self.raw.iter()
    }
    /// `(id, &element)` pairs in id order.
    pub fn iter_enumerated(&self) -> impl ExactSizeIterator<Item = (I, &T)> + '_ {
        self.raw.iter().enumerate().map(|(i, t)| (I::new(i), t))
    }
    /// All ids in order.
    pub fn ids(&self) -> impl ExactSizeIterator<Item = I> + 'static {
        (0..self.raw.len()).map(I::new)
    }
    /// The underlying slice.
    pub fn as_slice(&self) -> &[T] {
        &self.raw
    }
    /// The underlying mutable slice.
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.raw
    }
    /// Unwraps into the plain vector.
    pub fn into_vec(self) -> Vec<T> {
        self.raw
    }
    /// The element for `id`, if in range.
    pub fn get(&self, id: I) -> Option<&T> {
        self.raw.get(id.idx())
    }
}

impl<I: Idx, T> Index<I> for IndexVec<I, T> {
    type Output = T;
    #[inline]
    fn index(&self, id: I) -> &T {
        &self.raw[id.idx()]
    }
}

impl<I: Idx, T> IndexMut<I> for IndexVec<I, T> {
    #[inline]
    fn index_mut(&mut self, id: I) -> &mut T {
        &mut self.raw[id.idx()]
    }
}

impl<I: Idx, T> FromIterator<T> for IndexVec<I, T> {
    fn from_iter<It: IntoIterator<Item = T>>(iter: It) -> Self {
        Self::from_vec(iter.into_iter().collect())
    }
}

impl<'a, I: Idx, T> IntoIterator for &'a IndexVec<I, T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.raw.iter()
    }
}

/// One value per vertex (len = #V).
pub type VertexData<T> = IndexVec<VertexId, T>;
/// One value per face (len = #F).
pub type FaceData<T> = IndexVec<FaceId, T>;
/// One value per edge (len = #E).
pub type EdgeData<T> = IndexVec<EdgeId, T>;
/// One value per halfedge (len = 2 #E).
pub type HalfedgeData<T> = IndexVec<HalfedgeId, T>;
/// One value per corner (len = 3 #F).
pub type CornerData<T> = IndexVec<CornerId, T>;
