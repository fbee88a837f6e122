"""The feature extractors: shapes, the projection of eq 2.7, and the stacking difference."""

import numpy as np
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from recogniser.classifier import BiasCompensatedKNN
from recogniser.features import CanonicalVariates, StackedPCA, VectorisedPCA


@parametrize_with_checks(
    [
        StackedPCA(),
        VectorisedPCA(n_components=2),
        CanonicalVariates(n_components=2),
        BiasCompensatedKNN(),
        BiasCompensatedKNN(compensate=False),
    ]
)
def test_scikit_learn_conformance(estimator, check):
    check(estimator)


@pytest.fixture
def collection():
    rng = np.random.default_rng(3)
    return rng.normal(size=(12, 3, 20))  # n = 12 trajectories, d = 3, l = 20


def test_stacked_pca_shapes(collection):
    model = StackedPCA(n_modes=2).fit(collection)
    assert model.components_.shape == (2, 20)
    assert model.transform(collection).shape == (12, 6)  # m * d = the seed's d = 6


def test_stacked_pca_basis_is_the_left_singular_vectors_of_the_l_by_nd_stack(collection):
    n, d, l = collection.shape
    stacked = np.concatenate([trajectory.T for trajectory in collection], axis=1)  # l x nd
    assert stacked.shape == (l, n * d)
    U, _, _ = np.linalg.svd(stacked - stacked.mean(axis=0), full_matrices=False)
    model = StackedPCA(n_modes=3).fit(collection)
    # Same subspace (signs of singular vectors are arbitrary).
    np.testing.assert_allclose(np.abs(model.components_ @ U[:, :3]), np.eye(3), atol=1e-10)


def test_projection_is_U_transpose_times_the_trajectory(collection):
    model = StackedPCA(n_modes=2, centre=False).fit(collection)
    x = collection[0].T  # l x d
    y = model.components_ @ x  # y = U_1:m^T x, an m x d loading matrix (eq 2.7)
    np.testing.assert_allclose(model.transform(collection[:1])[0], y.ravel())


def test_centring_removes_each_dimensions_temporal_mean(collection):
    model = StackedPCA(n_modes=2, centre=True).fit(collection)
    shifted = collection + np.array([5.0, -2.0, 7.0])[None, :, None]
    np.testing.assert_allclose(model.transform(shifted), model.transform(collection), atol=1e-9)
    plain = StackedPCA(n_modes=2, centre=False).fit(collection)
    assert not np.allclose(plain.transform(shifted), plain.transform(collection))


def test_proposed_and_traditional_stacking_differ(collection):
    proposed = StackedPCA(n_modes=2).fit(collection)
    traditional = VectorisedPCA(n_components=6).fit(collection)
    # One temporal basis of length l shared by all d dimensions, against modes of length l*d.
    assert proposed.components_.shape == (2, 20)
    assert traditional.components_.shape == (6, 60)
    # The proposed loadings move with a spatial rotation of the trajectories; the shared
    # temporal basis means rotating x into y rotates the loadings the same way.
    rotate = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    rotated = np.einsum("ij,njl->nil", rotate, collection)
    loadings = proposed.transform(collection).reshape(-1, 2, 3)
    rotated_loadings = StackedPCA(n_modes=2).fit(rotated).transform(rotated).reshape(-1, 2, 3)
    # The stack's column space is unchanged by mixing dimensions, so the basis (up to sign)
    # is too and the loadings rotate exactly.
    expected = np.einsum("ij,nmj->nmi", rotate, loadings)
    assert np.allclose(np.abs(rotated_loadings), np.abs(expected), atol=1e-8)


def test_traditional_pca_matches_scikit_learn_pca(collection):
    from sklearn.decomposition import PCA

    flat = collection.reshape(12, -1)
    ours = VectorisedPCA(n_components=4).fit(collection).transform(collection)
    theirs = PCA(n_components=4).fit(flat).transform(flat)
    np.testing.assert_allclose(np.abs(ours), np.abs(theirs), atol=1e-8)


def test_canonical_variates_separate_classes_better_than_pca():
    rng = np.random.default_rng(0)
    n = 40
    means = rng.normal(size=(3, 2, 10))
    # Noise much larger along some features than the class differences: PCA follows the
    # noise, canonical variates the classes.
    spread = np.linspace(0.5, 5.0, 20).reshape(2, 10)
    X = np.concatenate([m + spread * rng.normal(size=(n, 2, 10)) for m in means])
    y = np.repeat([0, 1, 2], n)
    cv = CanonicalVariates(n_components=2).fit(X, y).transform(X)
    pca = VectorisedPCA(n_components=2).fit(X).transform(X)

    def fisher(features):
        centres = np.array([features[y == c].mean(axis=0) for c in range(3)])
        within = np.mean([features[y == c].var(axis=0).sum() for c in range(3)])
        return centres.var(axis=0).sum() / within

    assert fisher(cv) > 2 * fisher(pca)


def test_canonical_variates_keep_more_than_c_minus_1_directions():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(30, 3, 8))
    y = np.repeat(["a", "b", "c"], 10)
    assert CanonicalVariates(n_components=6).fit(X, y).transform(X).shape == (30, 6)


def test_univariate_input_is_one_dimension():
    X = np.random.default_rng(0).normal(size=(5, 16))
    assert StackedPCA(n_modes=2).fit(X).transform(X).shape == (5, 2)
