# doc/Makefile.inc: the man pages, one per public function of include/volpack.h
# (doc/<function>.3) plus the overview doc/volpack.3.  Included by Makefile.am.
# "make check" (check-api) fails if this list and the header disagree.
# The man pages refer to the documents below by their installed place,
# $(docdir) (/usr/local/share/doc/volpack-stereo with the default prefix).
dist_man3_MANS = \
	doc/volpack.3 \
	doc/vpBicubicFilter.3 \
	doc/vpBoxFilter.3 \
	doc/vpBruteForceRender.3 \
	doc/vpClassifyScalars.3 \
	doc/vpClassifyScanline.3 \
	doc/vpClassifyVolume.3 \
	doc/vpClearTimer.3 \
	doc/vpCreateContext.3 \
	doc/vpCreateMinMaxOctree.3 \
	doc/vpCrossProduct.3 \
	doc/vpCurrentMatrix.3 \
	doc/vpDestroyClassifiedVolume.3 \
	doc/vpDestroyContext.3 \
	doc/vpDestroyMinMaxOctree.3 \
	doc/vpEnable.3 \
	doc/vpExtract.3 \
	doc/vpGaussianFilter.3 \
	doc/vpGetError.3 \
	doc/vpGetErrorString.3 \
	doc/vpGetImage.3 \
	doc/vpGetLight.3 \
	doc/vpGetMaterial.3 \
	doc/vpGetMatrix.3 \
	doc/vpGetTimer.3 \
	doc/vpGetd.3 \
	doc/vpGeti.3 \
	doc/vpGetp.3 \
	doc/vpIdentity3.3 \
	doc/vpIdentity4.3 \
	doc/vpIdentityMatrix.3 \
	doc/vpLinearFilter.3 \
	doc/vpLoadClassifiedVolume.3 \
	doc/vpLoadContext.3 \
	doc/vpLoadMinMaxOctree.3 \
	doc/vpLoadRawVolume.3 \
	doc/vpMatrixMult4.3 \
	doc/vpMatrixVectorMult4.3 \
	doc/vpMinMaxOctreeThreshold.3 \
	doc/vpMultMatrix.3 \
	doc/vpNormal.3 \
	doc/vpNormalIndex.3 \
	doc/vpNormalize3.3 \
	doc/vpOctreeMask.3 \
	doc/vpRamp.3 \
	doc/vpRenderClassifiedVolume.3 \
	doc/vpRenderRawVolume.3 \
	doc/vpRenderRayCast.3 \
	doc/vpRenderStereo.3 \
	doc/vpResample.3 \
	doc/vpResample2D.3 \
	doc/vpResample3D.3 \
	doc/vpRotate.3 \
	doc/vpScale.3 \
	doc/vpScanlineNormals.3 \
	doc/vpSetCallback.3 \
	doc/vpSetClassifierTable.3 \
	doc/vpSetClientData.3 \
	doc/vpSetDebug.3 \
	doc/vpSetDepthCueing.3 \
	doc/vpSetFilter.3 \
	doc/vpSetImage.3 \
	doc/vpSetLight.3 \
	doc/vpSetLookupShader.3 \
	doc/vpSetMaterial.3 \
	doc/vpSetMatrix.3 \
	doc/vpSetRawVoxels.3 \
	doc/vpSetShadowLookupShader.3 \
	doc/vpSetVolumeSize.3 \
	doc/vpSetVoxelField.3 \
	doc/vpSetVoxelSize.3 \
	doc/vpSetd.3 \
	doc/vpSeti.3 \
	doc/vpShadeTable.3 \
	doc/vpSolveSystem4.3 \
	doc/vpStoreClassifiedVolume.3 \
	doc/vpStoreContext.3 \
	doc/vpStoreMinMaxOctree.3 \
	doc/vpStoreRawVolume.3 \
	doc/vpTracePixel.3 \
	doc/vpTranslate.3 \
	doc/vpTranspose.3 \
	doc/vpVolumeNormals.3 \
	doc/vpWindow.3 \
	doc/vpWindowPHIGS.3

# The manual's chapters, installed in $(docdir) and distributed.
dist_doc_DATA = \
	doc/stereo.md \
	doc/raycast.md \
	doc/speed.md \
	doc/hardening.md

# the page of the installed command (installed with it: it needs OpenImageIO)
EXTRA_DIST += doc/vpstereo.1
if HAVE_OIIO
dist_man1_MANS = doc/vpstereo.1
endif
