"""The add-on's operators: set up the passes, convert rendered frames,
edit the parameter list, report an error from a handler."""
import os

import bpy
from bpy.props import StringProperty

from . import handlers, passes, runner


class COMICPASS_OT_setup_passes(bpy.types.Operator):
    """Enable the render passes comicpass reads on every view layer, give
    objects and materials left at pass index 0 an index of their own, and
    set multilayer EXR output with full-float data passes"""
    bl_idname = "comicpass.setup_passes"
    bl_label = "Set Up Passes"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        changed = passes.enable_passes(context.scene)
        changed += passes.number_pass_indices(context.scene)
        for line in changed:
            print("comicpass: set %s" % line)
        if changed:
            self.report({"INFO"}, "comicpass: %d settings changed: %s"
                        % (len(changed), "; ".join(changed[:6])
                           + ("; ..." if len(changed) > 6 else "")))
        else:
            self.report({"INFO"}, "comicpass: the scene was already set up")
        return {"FINISHED"}


class COMICPASS_OT_convert_frames(bpy.types.Operator):
    """Run comicpass over the frames already rendered to the render output
    path, for the scene's frame range"""
    bl_idname = "comicpass.convert_frames"
    bl_label = "Convert Rendered Frames"

    def execute(self, context):
        scene = context.scene
        frames = list(range(scene.frame_start, scene.frame_end + 1,
                            max(1, scene.frame_step)))
        wm = context.window_manager
        wm.progress_begin(0, len(frames))
        done, missing, failed = 0, [], []
        try:
            for i, frame in enumerate(frames):
                exr = scene.render.frame_path(frame=frame)
                if not os.path.isfile(exr):
                    missing.append(frame)
                else:
                    try:
                        runner.run(scene, exr, frame)
                        done += 1
                    except runner.ComicpassError as e:
                        failed.append(frame)
                        print("comicpass: frame %d: %s" % (frame, e))
                        handlers.state["last_error"] = "frame %d: %s" % (frame, e)
                wm.progress_update(i + 1)
        finally:
            wm.progress_end()
        summary = "comicpass: %d of %d frames converted" % (done, len(frames))
        if missing:
            summary += "; not rendered: %s" % ", ".join(map(str, missing[:10]))
        if failed:
            summary += "; failed: %s (see the console)" % ", ".join(
                map(str, failed[:10]))
            self.report({"ERROR"}, summary)
        else:
            self.report({"WARNING"} if missing else {"INFO"}, summary)
        return {"FINISHED"} if done else {"CANCELLED"}


class COMICPASS_OT_parameter_add(bpy.types.Operator):
    """Add a parameter (passed as --set KEY=VALUE)"""
    bl_idname = "comicpass.parameter_add"
    bl_label = "Add Parameter"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = context.scene.comicpass
        item = settings.parameters.add()
        item.key = "outline.radius"
        item.value = "2"
        settings.active_parameter = len(settings.parameters) - 1
        return {"FINISHED"}


class COMICPASS_OT_parameter_remove(bpy.types.Operator):
    """Remove the selected parameter"""
    bl_idname = "comicpass.parameter_remove"
    bl_label = "Remove Parameter"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = context.scene.comicpass
        if 0 <= settings.active_parameter < len(settings.parameters):
            settings.parameters.remove(settings.active_parameter)
            settings.active_parameter = max(0, settings.active_parameter - 1)
        return {"FINISHED"}


class COMICPASS_OT_report_error(bpy.types.Operator):
    """Show a comicpass problem in the status bar (used by the handlers)"""
    bl_idname = "comicpass.report_error"
    bl_label = "Comicpass Error"
    bl_options = {"INTERNAL"}

    message: StringProperty()

    def execute(self, context):
        self.report({"ERROR"}, "comicpass: " + self.message)
        return {"FINISHED"}

    def invoke(self, context, event):
        # The handlers call this from Python, and Blender only prints the
        # reports of an operator a script calls; those of one still running
        # when the call returns go to the window, whose status bar shows
        # them. So the report is made from modal(), at the first timer tick.
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.01, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        context.window_manager.event_timer_remove(self._timer)
        return self.execute(context)


CLASSES = (COMICPASS_OT_setup_passes, COMICPASS_OT_convert_frames,
           COMICPASS_OT_parameter_add, COMICPASS_OT_parameter_remove,
           COMICPASS_OT_report_error)

