// The k nearest other points of every point of a cloud (Euclidean in x, y, z): LAME's k-NN
// affinity over the 3D points (the reading; LAME's own kNN is over the features).
//
// Search: the cloud is voxelised with sparse_conv's voxelize (cells of `cell` metres, its
// CoordHashTable mapping each occupied cell to its CSR list of points); each point visits
// the rings of cells at Chebyshev distance r = 0, 1, 2, ... around its own cell and keeps its
// k best candidates. A point of an unvisited ring is farther than r * cell (its cell index
// differs by more than r on some axis), so the search stops once the k-th best is within
// r * cell, or every cell has been visited. The result is exact: the same neighbours, in the
// same order, as the brute-force reference.
#pragma once
#include <cstdint>

#include "sparse_conv/hash_table.h"
#include "sparse_conv/voxelize.h"
#include "tensor/tensor.h"

namespace comac::methods {

struct KnnGraph {
  int64_t n = 0, k = 0;  // k = min(requested k, n - 1)
  // [n, k]: row i holds its k nearest other points, nearest first; equal distances in
  // ascending index order. Distances are computed in double from the float coordinates.
  IntTensor neighbours;
};

class KnnSearch {
 public:
  // points [n, >= 3]; k >= 1; cell > 0 (metres). A non-finite coordinate is a comac::Error.
  void build(KnnGraph& g, const Tensor& points, int64_t k, double cell);
  int64_t last_cells() const { return vox_.num_voxels; }

 private:
  sparse::CoordHashTable table_;
  sparse::Voxelization vox_;
};

// O(n^2) brute force with the same ordering (the reference the search is tested against).
void knn_graph_reference(KnnGraph& g, const Tensor& points, int64_t k);

}  // namespace comac::methods
