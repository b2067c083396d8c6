// The Eigen decompositions of npoint_core/linalg.hpp, instantiated once.
#include "npoint_core/linalg.hpp"

namespace npoint {

Svd3 svd3(const Mat3& A) {
    const Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    return {svd.matrixU(), svd.singularValues(), svd.matrixV()};
}

Eig9 eig9(const Mat9& C) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e{Eigen::MatrixXd(C)};
    return {e.eigenvalues(), e.eigenvectors()};
}

double min_eigenvalue(const Eigen::MatrixXd& S) {
    return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S, Eigen::EigenvaluesOnly).eigenvalues()(0);
}

namespace {

// Cyclic Jacobi on the upper triangle (Rutishauser's update of the diagonal), on A / 2^e.
template <int n>
double jacobi_min_eigenvalue(const double* a_in) {
    double big = 0.0;
    for (int i = 0; i < n * n; ++i) big = std::max(big, std::fabs(a_in[i]));
    if (!std::isfinite(big)) return std::numeric_limits<double>::quiet_NaN();  // also NaN
    if (big == 0.0) return 0.0;
    const int e = std::ilogb(big);  // A / 2^e (exact): no over- or underflow
    double a[n][n], d[n];
    double norm2 = 0.0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            a[i][j] = std::scalbn(a_in[n * i + j], -e);
            norm2 += a[i][j] * a[i][j];
        }
    for (int i = 0; i < n; ++i) d[i] = a[i][i];
    const double tol2 = norm2 * (kU * kU);  // converged: ‖off(A)‖_F ≤ u‖A‖_F
    for (int sweep = 0; sweep < 60; ++sweep) {
        double off2 = 0.0;
        for (int p = 0; p < n; ++p)
            for (int q = p + 1; q < n; ++q) off2 += a[p][q] * a[p][q];
        if (!(2.0 * off2 > tol2)) break;
        for (int p = 0; p < n; ++p)
            for (int q = p + 1; q < n; ++q) {
                const double apq = a[p][q];
                if (apq == 0.0) continue;
                // the rotation that zeroes a[p][q]: t = tan θ, the smaller root of
                // t² + 2τt − 1 = 0 (τ = (d_q − d_p) / (2 a_pq)), without overflow
                const double tau = (d[q] - d[p]) / (2.0 * apq);
                const double t = std::fabs(tau) > 1e150
                                     ? 0.5 / tau
                                     : std::copysign(1.0, tau) /
                                           (std::fabs(tau) + std::sqrt(1.0 + tau * tau));
                const double c = 1.0 / std::sqrt(1.0 + t * t), s = t * c;
                d[p] -= t * apq;
                d[q] += t * apq;
                a[p][q] = 0.0;
                for (int k = 0; k < p; ++k) {
                    const double x = a[k][p], y = a[k][q];
                    a[k][p] = c * x - s * y;
                    a[k][q] = s * x + c * y;
                }
                for (int k = p + 1; k < q; ++k) {
                    const double x = a[p][k], y = a[k][q];
                    a[p][k] = c * x - s * y;
                    a[k][q] = s * x + c * y;
                }
                for (int k = q + 1; k < n; ++k) {
                    const double x = a[p][k], y = a[q][k];
                    a[p][k] = c * x - s * y;
                    a[q][k] = s * x + c * y;
                }
            }
    }
    double m = d[0];
    for (int i = 1; i < n; ++i) m = std::min(m, d[i]);
    return std::scalbn(m, e);
}

}  // namespace

double min_eigenvalue_small(const double* a, int n) {
    switch (n) {
        case 1: return jacobi_min_eigenvalue<1>(a);
        case 2: return jacobi_min_eigenvalue<2>(a);
        case 3: return jacobi_min_eigenvalue<3>(a);
        case 4: return jacobi_min_eigenvalue<4>(a);
        case 5: return jacobi_min_eigenvalue<5>(a);
        case 6: return jacobi_min_eigenvalue<6>(a);
        case 7: return jacobi_min_eigenvalue<7>(a);
        case 8: return jacobi_min_eigenvalue<8>(a);
        default: return std::numeric_limits<double>::quiet_NaN();
    }
}

Eigen::VectorXd lu_solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
    return A.partialPivLu().solve(b);
}

Eigen::VectorXd ldlt_solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
    return A.ldlt().solve(b);
}

Eigen::VectorXd qr_solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
    return A.householderQr().solve(b);
}

Eigen::MatrixXd qr_null_space(const Eigen::MatrixXd& M) {
    const Eigen::Index m = M.rows(), k = M.cols();
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(M);
    Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(m, m - k);
    Z.bottomRows(m - k).setIdentity();
    return qr.householderQ() * Z;
}

Eigen::MatrixXd hessenberg(const Eigen::MatrixXd& A) {
    return Eigen::HessenbergDecomposition<Eigen::MatrixXd>(A).matrixH();
}

}  // namespace npoint
