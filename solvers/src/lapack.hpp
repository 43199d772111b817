// Fortran BLAS / LAPACK (LP64) as the dense backends call them, with gfortran's hidden string
// lengths (one std::size_t per character argument, after the others). Column-major storage, so
// an Eigen::MatrixXd's data() can be passed as it is. Linked through LAPACK::LAPACK / BLAS::BLAS
// (Debian alternatives: OpenBLAS when libopenblas0-openmp is installed).
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

extern "C" {
void dpotrf_(const char* uplo, const int* n, double* a, const int* lda, int* info, std::size_t);
void dpotrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda, double* b,
             const int* ldb, int* info, std::size_t);
void dtrsm_(const char* side, const char* uplo, const char* transa, const char* diag, const int* m, const int* n,
            const double* alpha, const double* a, const int* lda, double* b, const int* ldb, std::size_t, std::size_t,
            std::size_t, std::size_t);
void dsyrk_(const char* uplo, const char* trans, const int* n, const int* k, const double* alpha, const double* a,
            const int* lda, const double* beta, double* c, const int* ldc, std::size_t, std::size_t);
void dgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k, const double* alpha,
            const double* a, const int* lda, const double* b, const int* ldb, const double* beta, double* c,
            const int* ldc, std::size_t, std::size_t);
// SVD A = U S V^T (jobu / jobvt: 'A' all, 'S' the first min(m, n), 'N' none).
void dgesvd_(const char* jobu, const char* jobvt, const int* m, const int* n, double* a, const int* lda, double* s,
             double* u, const int* ldu, double* vt, const int* ldvt, double* work, const int* lwork, int* info,
             std::size_t, std::size_t);
// QR with column pivoting A P = Q R (jpvt: 1-based column of A at each position).
void dgeqp3_(const int* m, const int* n, double* a, const int* lda, int* jpvt, double* tau, double* work,
             const int* lwork, int* info);
// Minimum-norm least squares by the SVD (singular values below rcond * s_max are zero).
void dgelsd_(const int* m, const int* n, const int* nrhs, double* a, const int* lda, double* b, const int* ldb,
             double* s, const double* rcond, int* rank, double* work, const int* lwork, int* iwork, int* info);
}

namespace jamkit::solvers::lapack {

// A dimension as LAPACK's 32-bit int, or an error naming what is too large.
inline int dim(std::int64_t v, const char* what) {
  if (v < 0 || v > 2147483647) throw std::runtime_error(std::string(what) + " too large for 32-bit LAPACK: " + std::to_string(v));
  return static_cast<int>(v);
}

// LAPACK's optimal workspace after a query (lwork = -1 puts it in work[0]).
inline int workspace(double query) { return query < 1.0 ? 1 : static_cast<int>(query) + 1; }

}  // namespace jamkit::solvers::lapack
