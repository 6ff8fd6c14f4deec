/* colorservo — frame memory on transparent huge pages for the elements' buffer pools.
 *
 * GstCsFrameAllocator ("colorservo-frame") hands out plain system memory from
 * cs_frame_alloc (lib/colorservo/common.h): zeroed, and for blocks of at least
 * CS_FRAME_HUGE_MIN bytes 2 MiB-aligned and advised MADV_HUGEPAGE, so that a frame
 * whose rows are visited sparsely (a search window) costs a few TLB entries instead
 * of one per 4 KiB page. Map and unmap are trivial; share, copy and is_span behave
 * as for system memory. Memories keep this allocator as their GstMemory.allocator,
 * so a buffer's origin can be checked (gst_allocator_find ("colorservo-frame")).
 */
#ifndef __GST_CS_MEMORY_H__
#define __GST_CS_MEMORY_H__

#include <gst/gst.h>

G_BEGIN_DECLS

/* The name the allocator is registered under (gst_allocator_find) and its mem_type. */
#define GST_CS_FRAME_ALLOCATOR_NAME "colorservo-frame"
#define GST_CS_FRAME_MEMORY_TYPE "CsFrameMemory"

#define GST_TYPE_CS_FRAME_ALLOCATOR (gst_cs_frame_allocator_get_type ())
G_DECLARE_FINAL_TYPE (GstCsFrameAllocator, gst_cs_frame_allocator, GST, CS_FRAME_ALLOCATOR,
    GstAllocator)

/* The process-wide instance, registered as GST_CS_FRAME_ALLOCATOR_NAME on first use.
 * Transfer full: unref it when done. */
GstAllocator *gst_cs_frame_allocator_get (void);

/* TRUE when mem comes from the frame allocator (a share of such memory included). */
gboolean gst_cs_is_frame_memory (GstMemory * mem);

G_END_DECLS

#endif
